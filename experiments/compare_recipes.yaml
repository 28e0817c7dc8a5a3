# The paper's equations against the authors' released code: the same TeFlow objective trained with
# the paper-literal options (the default of every experiment) and with every choice of the released
# code (base/teflow_released.yaml). Not a table of the paper: it decides which recipe the main job
# uses (docs/experiments.md has the measurements and the decision).
#   teflow-run experiments/compare_recipes.yaml [--profile smoke|cpu|paper]
#   teflow targets experiments/compare_recipes.yaml [--set 'labels.chain=[{name: ground_truth}]']
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: compare_recipes
  title: "TeFlow recipes: the paper's equations against the released code"
  description: >
    Both rows train DeltaFlow with the full candidate pool on the same data; the released row sets
    the reference weight, matching against all points, t-1/t+1 only, the reference loss form, the
    small-cluster skip, clustered other-frame labels and no target without an external candidate.
    The paper's number is its TeFlow row (tab:candidate_pool, both); the paper does not say which
    recipe produced it.
  reference_variant: paper
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  paper:
    description: the paper's equations (the default options)
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293}
  released:
    description: every choice of the released code (base/teflow_released.yaml)
    extends: [base/teflow_released.yaml]
