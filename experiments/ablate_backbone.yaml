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
        options: {num_frames: 5}  # voxels, range and width: backbone/flow4d's size for the profile
    paper: {bucketed_epe.dynamic.mean: 0.330, bucketed_epe.dynamic.car: 0.254,
            bucketed_epe.dynamic.other_vehicles: 0.326, bucketed_epe.dynamic.pedestrian: 0.329,
            bucketed_epe.dynamic.wheeled_vru: 0.411, threeway_epe.three_way: 0.0570}
  deltaflow:
    description: DeltaFlow, 5 frames (proposed)
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
