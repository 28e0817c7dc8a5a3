# Candidate-pool ablation of TeFlow: which motion candidates enter the temporal ensembling vote.
#   teflow-run experiments/ablate_pool.yaml [--profile smoke|cpu|paper]
# The main job trains with the released code's recipe (base/teflow_released.yaml): on the cpu profile
# it measured better than the paper-literal options, in its targets and trained, and its steps are
# shorter (the numbers: docs/experiments-history.md, "Measured: the two recipes trained"; docs/results.md has the
# current table). Drop that base to train with the paper's equations.
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/teflow_released.yaml, base/profiles.yaml]

experiment:
  name: ablate_pool
  title: Ablation of the candidate pool (internal / external / both)
  paper_table: tab:candidate_pool
  description: >
    Internal = the network's own mean cluster flow; external = nearest-neighbour motion candidates
    from the other frames; both = the proposed pool of Eq. full_pool. Dynamic Bucket-Normalized EPE
    on the validation split (paper: Argoverse 2 val).
  reference_variant: both
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}

variants:
  internal_only:
    description: network candidate only (no geometric cues)
    set: {supervisor.options.candidate_pool: internal}
    paper: {bucketed_epe.dynamic.mean: 0.455, bucketed_epe.dynamic.car: 0.232,
            bucketed_epe.dynamic.other_vehicles: 0.481, bucketed_epe.dynamic.pedestrian: 0.505,
            bucketed_epe.dynamic.wheeled_vru: 0.601}
  external_only:
    description: multi-frame nearest-neighbour candidates only
    set: {supervisor.options.candidate_pool: external}
    paper: {bucketed_epe.dynamic.mean: 0.321, bucketed_epe.dynamic.car: 0.278,
            bucketed_epe.dynamic.other_vehicles: 0.403, bucketed_epe.dynamic.pedestrian: 0.281,
            bucketed_epe.dynamic.wheeled_vru: 0.321}
  both:
    description: internal + external candidates (proposed)
    set: {supervisor.options.candidate_pool: both}
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293}
