# TeFlow = the DeltaFlow backbone trained with the TeFlow temporal-ensembling supervisor.
model:
  name: deltaflow
  options:
    num_frames: 5                                  # t-3, t-2, t-1, t and t+1
    decay_factor: 0.4
    # voxel_size, point_cloud_range and planes: the profile's size, declared by backbone/deltaflow

supervisor:
  name: teflow
  options:
    candidate_pool: both          # internal | external | both (Eq. full_pool)
    top_k: 5                      # external candidates per frame and cluster
    time_decay: 0.9               # gamma of Eq. rel_weight
    cos_threshold: 0.7071         # voting inlier threshold
    weights: {chamfer: 1.0, static_flow: 1.0, dynamic_chamfer: 1.0, dynamic_cluster: 1.0}
