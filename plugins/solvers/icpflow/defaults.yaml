# solver/icpflow — defaults (IcpFlowOptions is the source of truth); OpenSceneFlow's conf/model/icpflow.yaml.
thres_dist: 0.1            # histogram cell, ICP correspondence and inlier distance (m)
translation_frame: 1.67    # largest cluster motion per frame (m): histogram range, acceptance
thres_iou: 0.2             # smallest min(IoU_src, IoU_dst) of an accepted pair
max_points: 10000          # larger segments are randomly subsampled to this
min_cluster_size: 20       # HDBSCAN's smallest cluster; the smallest registered segment
max_clusters: 200          # clusters kept after HDBSCAN (the largest)
thres_box: 0.1             # smallest ratio of matching sorted bounding-box sides
thres_rot: 0.1             # largest roll and pitch, fraction of 90 degrees
thres_error: 0.2           # largest min(mean NN error) of a kept match (m)
icp_iterations: 100        # ICP iterations per pair at most
relative_rmse: 1.0e-6      # ICP stops when the RMSE falls by at most this fraction
top_k: 5                   # histogram peaks tried besides the zero translation
nms_kernel: 11             # non-maximum suppression window (cells, odd)
point_cloud_range: [-51.2, -51.2, -3.0, 51.2, 51.2, 3.0]
