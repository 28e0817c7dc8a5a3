# solver/fastnsf — defaults (FastNsfOptions is the source of truth); OpenSceneFlow's conf/model/fastnsf.yaml.
filter_size: 128          # width of every hidden layer
layer_size: 8             # hidden layers of the MLP
act_fn: relu              # relu | sigmoid
iterations: 5000          # at most this many Adam steps per pair (itr_num)
lr: 8.0e-3                # Adam, no weight decay
min_delta: 5.0e-5         # an iteration improves when the loss drops by more than this
early_patience: 10        # stop after this many iterations without improvement (0 = never)
grid_factor: 10.0         # cells per metre of the distance field (0.1 m cells)
init_weight: true         # Xavier-uniform weights, zero biases
point_cloud_range: [-51.2, -51.2, -3.0, 51.2, 51.2, 3.0]
