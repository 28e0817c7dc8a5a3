# solver/nsfp — defaults (NsfpOptions is the source of truth); OpenSceneFlow's conf/model/nsfp.yaml.
filter_size: 128          # width of every hidden layer
layer_size: 8             # hidden layers of each MLP
act_fn: relu              # relu | sigmoid
iterations: 5000          # at most this many Adam steps per pair (itr_num)
lr: 8.0e-3                # Adam, both networks, no weight decay
min_delta: 5.0e-5         # an iteration improves when the loss drops by more than this
early_patience: 30        # stop after this many iterations without improvement (0 = never)
truncate: 2.0             # squared nearest-neighbour distances >= this count 0 (m^2)
point_cloud_range: [-51.2, -51.2, -3.0, 51.2, 51.2, 3.0]
