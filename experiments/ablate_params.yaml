# Hyperparameter sensitivity of TeFlow (tab:ab_param): one of tau_cos, Top-K and gamma changed at a
# time from the default (tau_cos 0.7071, K = 5, gamma = 0.9).
#   teflow-run experiments/ablate_params.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: ablate_params
  title: Sensitivity to tau_cos, Top-K and gamma
  paper_table: tab:ab_param
  description: >
    The cosine threshold of the consensus matrix, the number of external candidates per frame and
    the temporal decay of the reliability weights. Paper numbers: Argoverse 2 val; Three-way EPE converted from cm to m.
  reference_variant: default
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  default:
    description: tau_cos = 0.7071 (45 deg), K = 5, gamma = 0.9
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
  cos_0:
    description: tau_cos = 0 (90 deg)
    set: {supervisor.options.cos_threshold: 0.0}
    paper: {bucketed_epe.dynamic.mean: 0.307, bucketed_epe.dynamic.car: 0.239,
            bucketed_epe.dynamic.other_vehicles: 0.365, bucketed_epe.dynamic.pedestrian: 0.291,
            bucketed_epe.dynamic.wheeled_vru: 0.332, threeway_epe.three_way: 0.0519}
  cos_0_9:
    description: tau_cos = 0.9 (the paper writes 20 deg; arccos 0.9 is 25.8 deg)
    set: {supervisor.options.cos_threshold: 0.9}
    paper: {bucketed_epe.dynamic.mean: 0.289, bucketed_epe.dynamic.car: 0.207,
            bucketed_epe.dynamic.other_vehicles: 0.356, bucketed_epe.dynamic.pedestrian: 0.294,
            bucketed_epe.dynamic.wheeled_vru: 0.297, threeway_epe.three_way: 0.0442}
  k_20:
    description: Top-K = 20
    set: {supervisor.options.top_k: 20}
    paper: {bucketed_epe.dynamic.mean: 0.353, bucketed_epe.dynamic.car: 0.283,
            bucketed_epe.dynamic.other_vehicles: 0.355, bucketed_epe.dynamic.pedestrian: 0.312,
            bucketed_epe.dynamic.wheeled_vru: 0.463, threeway_epe.three_way: 0.0588}
  k_10:
    description: Top-K = 10
    set: {supervisor.options.top_k: 10}
    paper: {bucketed_epe.dynamic.mean: 0.307, bucketed_epe.dynamic.car: 0.241,
            bucketed_epe.dynamic.other_vehicles: 0.314, bucketed_epe.dynamic.pedestrian: 0.296,
            bucketed_epe.dynamic.wheeled_vru: 0.377, threeway_epe.three_way: 0.0511}
  gamma_1:
    description: gamma = 1 (no temporal decay)
    set: {supervisor.options.time_decay: 1.0}
    paper: {bucketed_epe.dynamic.mean: 0.303, bucketed_epe.dynamic.car: 0.224,
            bucketed_epe.dynamic.other_vehicles: 0.348, bucketed_epe.dynamic.pedestrian: 0.311,
            bucketed_epe.dynamic.wheeled_vru: 0.330, threeway_epe.three_way: 0.0473}
  gamma_0_5:
    description: gamma = 0.5
    set: {supervisor.options.time_decay: 0.5}
    paper: {bucketed_epe.dynamic.mean: 0.285, bucketed_epe.dynamic.car: 0.232,
            bucketed_epe.dynamic.other_vehicles: 0.308, bucketed_epe.dynamic.pedestrian: 0.290,
            bucketed_epe.dynamic.wheeled_vru: 0.311, threeway_epe.three_way: 0.0492}
