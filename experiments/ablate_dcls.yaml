# Dynamic cluster loss ablation (tab:dcls_term, Eq. our_dcls): the point-level term, the
# cluster-level term, or both.
#   teflow-run experiments/ablate_dcls.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: ablate_dcls
  title: Ablation of the dynamic cluster loss (point-level / cluster-level / both)
  paper_table: tab:dcls_term
  description: >
    Point-level: every cluster point weighs the same; cluster-level: every cluster weighs the same;
    L_dcls: their sum. Paper numbers: Argoverse 2 val.
  reference_variant: both
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}

variants:
  point:
    description: point-level term only
    set: {supervisor.options.dcls_terms: point}
    paper: {bucketed_epe.dynamic.mean: 0.351, bucketed_epe.dynamic.car: 0.258,
            bucketed_epe.dynamic.other_vehicles: 0.331, bucketed_epe.dynamic.pedestrian: 0.352,
            bucketed_epe.dynamic.wheeled_vru: 0.463}
  cluster:
    description: cluster-level term only
    set: {supervisor.options.dcls_terms: cluster}
    paper: {bucketed_epe.dynamic.mean: 0.356, bucketed_epe.dynamic.car: 0.222,
            bucketed_epe.dynamic.other_vehicles: 0.603, bucketed_epe.dynamic.pedestrian: 0.284,
            bucketed_epe.dynamic.wheeled_vru: 0.316}
  both:
    description: L_dcls = point-level + cluster-level (proposed)
    set: {supervisor.options.dcls_terms: both}
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293}
