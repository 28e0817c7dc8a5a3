# The ground-truth rungs: on the same data and backbone (DeltaFlow), replace one self-supervised
# piece at a time with the ground truth, to see which piece loses the most.
#   teflow-run experiments/diagnose.yaml [--profile smoke|cpu|paper]
#   teflow targets experiments/diagnose.yaml      # the target-quality table alone, no training
# supervised_balanced is the ceiling with deflowLoss averaged per object instead of per point (not
# the reference's loss; measured better on the cpu profile: docs/experiments.md, 2026-12-18).
# Reading it (docs/experiments.md): supervised → teflow_gt_labels is what TeFlow's loss costs with
# perfect labels; teflow_gt_labels → teflow what the label chain's labels cost; teflow → seflow
# what temporal ensembling gains over SeFlow's two-frame target. Rows marked † read the ground truth.
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: diagnose
  title: "Ground-truth rungs: supervised ceiling, TeFlow with oracle labels, TeFlow, SeFlow"
  description: >
    Not a table of the paper: a diagnosis. (a) the supervised ceiling (OpenSceneFlow's deflowLoss on
    the ground truth; (a') the same averaged per object), (b) TeFlow's loss with ground-truth labels (dynamic mask and instances),
    (c) TeFlow with the label chain (DUFOMap + HDBSCAN), (d) SeFlow with the label chain. The
    paper column: TeFlow's Argoverse 2 row (tab:candidate_pool, both) and SeFlow's (tab:big_av2,
    where it ran two frames; here it runs on the same five-frame backbone as the other rows). The
    paper has no supervised DeltaFlow row in this metric and no oracle-label row.
  reference_variant: teflow
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  supervised:
    description: "(a) supervised ceiling: deflowLoss on the ground-truth residual flow (oracle)"
    replace: {supervisor: {name: deflow, options: {}}}
  supervised_balanced:
    description: "(a') the ceiling with each object weighing the same (deflowLoss per object, balance: instances; oracle)"
    replace: {supervisor: {name: deflow, options: {balance: instances}}}
  teflow_gt_labels:
    description: "(b) TeFlow's loss with ground-truth labels (oracle labels: dynamic = residual >= 0.05 m/frame, clusters = instances)"
    replace: {labels: {chain: [{name: ground_truth}]}}
  teflow:
    description: "(c) TeFlow with the label chain (DUFOMap + HDBSCAN)"
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293}
  seflow:
    description: "(d) SeFlow's two-frame loss with the label chain"
    replace: {supervisor: {name: seflow, options: {}}}
    paper: {bucketed_epe.dynamic.mean: 0.309, bucketed_epe.dynamic.car: 0.214,
            bucketed_epe.dynamic.other_vehicles: 0.291, bucketed_epe.dynamic.pedestrian: 0.464,
            bucketed_epe.dynamic.wheeled_vru: 0.265, threeway_epe.three_way: 0.0486}
