# Comparison with the self-supervised baselines of tab:big_av2 that teflow implements: SeFlow (two
# frames), SeFlow++ (three frames) and TeFlow (five), all feed-forward on the DeltaFlow backbone
# (the paper's SeFlow row used DeFlow, SeFlow++ DeFlowPP). The optimisation baselines of the table
# (ego-motion flow, NSFP, FastNSF, ICP-Flow) are solver plugins that are not built yet.
#   teflow-run experiments/compare_baselines.yaml [--profile smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: compare_baselines
  title: Self-supervised feed-forward baselines (SeFlow, SeFlow++, TeFlow)
  paper_table: tab:big_av2
  description: >
    Each supervisor with its own number of frames, the same backbone and labels. Paper numbers:
    Argoverse 2 test leaderboard; Three-way EPE converted from cm to m.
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
  seflow:
    description: SeFlow (ECCV 2024), 2 frames
    replace: {supervisor: {name: seflow, options: {}}}
    set: {model.options.num_frames: 2}
    paper: {bucketed_epe.dynamic.mean: 0.309, bucketed_epe.dynamic.car: 0.214,
            bucketed_epe.dynamic.other_vehicles: 0.291, bucketed_epe.dynamic.pedestrian: 0.464,
            bucketed_epe.dynamic.wheeled_vru: 0.265, threeway_epe.three_way: 0.0486}
  seflowpp:
    description: SeFlow++ (HiMo), 3 frames
    replace: {supervisor: {name: seflowpp, options: {}}}
    set: {model.options.num_frames: 3}
    paper: {bucketed_epe.dynamic.mean: 0.264, bucketed_epe.dynamic.car: 0.209,
            bucketed_epe.dynamic.other_vehicles: 0.272, bucketed_epe.dynamic.pedestrian: 0.367,
            bucketed_epe.dynamic.wheeled_vru: 0.210, threeway_epe.three_way: 0.0440}
  teflow:
    description: TeFlow, 5 frames (proposed)
    paper: {bucketed_epe.dynamic.mean: 0.205, bucketed_epe.dynamic.car: 0.163,
            bucketed_epe.dynamic.other_vehicles: 0.227, bucketed_epe.dynamic.pedestrian: 0.253,
            bucketed_epe.dynamic.wheeled_vru: 0.177, threeway_epe.three_way: 0.0357}
