# Voting and aggregation ablation of TeFlow (tab:ab_voting): the directional consensus matrix M,
# the reliability weights w and the aggregation of the winner's agreeing candidates, each off in turn.
#   teflow-run experiments/ablate_voting.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: ablate_voting
  title: Ablation of candidate voting and aggregation (M, w, aggregation)
  paper_table: tab:ab_voting
  description: >
    Eq. direction (M), Eq. rel_weight (w) and Eq. avg_consesus_flow (aggregation) switched off one
    at a time. Paper numbers: Argoverse 2 val; Three-way EPE converted from cm to m.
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
  no_consensus:
    description: "w/o M (M = 1: every candidate agrees with every other)"
    set: {supervisor.options.consensus: false}
    paper: {bucketed_epe.dynamic.mean: 0.349, bucketed_epe.dynamic.car: 0.301,
            bucketed_epe.dynamic.other_vehicles: 0.408, bucketed_epe.dynamic.pedestrian: 0.292,
            bucketed_epe.dynamic.wheeled_vru: 0.394, threeway_epe.three_way: 0.0581}
  no_reliability:
    description: "w/o w (w = 1: no magnitude emphasis, no temporal decay)"
    set: {supervisor.options.reliability: false}
    paper: {bucketed_epe.dynamic.mean: 0.271, bucketed_epe.dynamic.car: 0.199,
            bucketed_epe.dynamic.other_vehicles: 0.300, bucketed_epe.dynamic.pedestrian: 0.285,
            bucketed_epe.dynamic.wheeled_vru: 0.302, threeway_epe.three_way: 0.0570}
  no_aggregation:
    description: w/o aggregation (the consensus winner alone is the target)
    set: {supervisor.options.aggregation: false}
    paper: {bucketed_epe.dynamic.mean: 0.289, bucketed_epe.dynamic.car: 0.226,
            bucketed_epe.dynamic.other_vehicles: 0.332, bucketed_epe.dynamic.pedestrian: 0.303,
            bucketed_epe.dynamic.wheeled_vru: 0.295, threeway_epe.three_way: 0.0461}
  teflow:
    description: the full voting pipeline (proposed)
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
