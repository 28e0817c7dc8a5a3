# Loss-item ablation (tab:fullabloss, Eq. total_loss): L_geom (multi-frame chamfer + dynamic
# chamfer), L_static and L_dcls on and off.
#   teflow-run experiments/ablate_loss.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: ablate_loss
  title: Ablation of the loss items (L_geom, L_static, L_dcls)
  paper_table: tab:fullabloss
  description: >
    L_geom = the multi-frame chamfer and dynamic chamfer terms; a term is off when its weight is 0.
    Paper numbers: Argoverse 2 val; Three-way EPE converted from cm to m.
  reference_variant: all
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  geom:
    description: L_geom only
    set: {supervisor.options.weights.static_flow: 0.0, supervisor.options.weights.dynamic_cluster: 0.0}
    paper: {bucketed_epe.dynamic.mean: 0.386, bucketed_epe.dynamic.car: 0.317,
            bucketed_epe.dynamic.other_vehicles: 0.586, bucketed_epe.dynamic.pedestrian: 0.297,
            bucketed_epe.dynamic.wheeled_vru: 0.343, threeway_epe.three_way: 0.0885}
  geom_static:
    description: L_geom + L_static
    set: {supervisor.options.weights.dynamic_cluster: 0.0}
    paper: {bucketed_epe.dynamic.mean: 0.458, bucketed_epe.dynamic.car: 0.321,
            bucketed_epe.dynamic.other_vehicles: 0.654, bucketed_epe.dynamic.pedestrian: 0.481,
            bucketed_epe.dynamic.wheeled_vru: 0.377, threeway_epe.three_way: 0.0637}
  dcls:
    description: L_dcls only
    set: {supervisor.options.weights.chamfer: 0.0, supervisor.options.weights.dynamic_chamfer: 0.0, supervisor.options.weights.static_flow: 0.0}
    paper: {bucketed_epe.dynamic.mean: 0.303, bucketed_epe.dynamic.car: 0.254,
            bucketed_epe.dynamic.other_vehicles: 0.310, bucketed_epe.dynamic.pedestrian: 0.285,
            bucketed_epe.dynamic.wheeled_vru: 0.362, threeway_epe.three_way: 0.0853}
  static_dcls:
    description: L_static + L_dcls
    set: {supervisor.options.weights.chamfer: 0.0, supervisor.options.weights.dynamic_chamfer: 0.0}
    paper: {bucketed_epe.dynamic.mean: 0.313, bucketed_epe.dynamic.car: 0.233,
            bucketed_epe.dynamic.other_vehicles: 0.402, bucketed_epe.dynamic.pedestrian: 0.296,
            bucketed_epe.dynamic.wheeled_vru: 0.321, threeway_epe.three_way: 0.0484}
  all:
    description: L_geom + L_static + L_dcls (proposed)
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
