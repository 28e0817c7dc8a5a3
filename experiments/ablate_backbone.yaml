# Backbone ablation (tab:diff_backbone): the TeFlow objective training Flow4D and DeltaFlow, five
# input frames each, on the same voxel range.
#   teflow-run experiments/ablate_backbone.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: ablate_backbone
  title: TeFlow with different multi-frame backbones (Flow4D, DeltaFlow)
  paper_table: tab:diff_backbone
  description: >
    The supervisor is unchanged; only the backbone differs. Flow4D at its reference widths and
    0.2 m voxels, DeltaFlow at the paper's. Paper numbers: Argoverse 2 val; Three-way EPE converted from cm to m.
  reference_variant: deltaflow
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  flow4d:
    description: Flow4D (4-D spatio-temporal convolutions), 5 frames
    replace:
      model:
        name: flow4d
        options: {num_frames: 5, voxel_size: [0.2, 0.2, 0.2], point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0],
                  model_size: 16}
    profiles:                     # the global profiles scale DeltaFlow's widths; these scale Flow4D's
      smoke: {model.options.voxel_size: [0.6, 0.6, 0.375], model.options.point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0],
              model.options.model_size: 4}
      cpu: {model.options.voxel_size: [0.3, 0.3, 0.3], model.options.model_size: 8}
    paper: {bucketed_epe.dynamic.mean: 0.330, bucketed_epe.dynamic.car: 0.254,
            bucketed_epe.dynamic.other_vehicles: 0.326, bucketed_epe.dynamic.pedestrian: 0.329,
            bucketed_epe.dynamic.wheeled_vru: 0.411, threeway_epe.three_way: 0.0570}
  deltaflow:
    description: DeltaFlow, 5 frames (proposed)
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
