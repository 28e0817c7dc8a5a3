# Window-length ablation (tab:frame): TeFlow with 2, 4, 5, 6 and 8 input frames, and two-frame
# SeFlow, all on the DeltaFlow backbone. The window is the backbone's num_frames; TeFlow's pool and
# chamfer use every frame of it (t-h ... t-1 and t+1, Eq. full_pool).
#   teflow-run experiments/ablate_frames.yaml [--profile smoke|cpu|paper]
# TeFlow trains with the released code's recipe (base/teflow_released.yaml) except its pool and
# chamfer frames: the released code uses only t-1 and t+1, which would leave the window length
# nothing to do but widen the backbone's input. On the cpu profile this recipe's targets (median /
# mean error 0.094 / 0.326 m/frame at 5 frames) beat the paper-literal options' (0.157 / 1.195), and
# every TeFlow row trained better over three seeds (means 0.84-0.90 against 0.89-1.07; docs/
# experiments-history.md, "ablate_frames on the released recipe with the whole window").
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/teflow_released.yaml, base/profiles.yaml]

supervisor:
  options: {pool_frames: all, chamfer_frames: all}

experiment:
  name: ablate_frames
  title: Number of input frames (SeFlow two-frame vs TeFlow 2-8 frames)
  paper_table: tab:frame
  description: >
    Same backbone (DeltaFlow) for every row; SeFlow's objective with two frames against TeFlow's
    with a growing window. Paper numbers: Argoverse 2 val; Three-way EPE converted from cm to m.
  reference_variant: teflow_5
  default_profile: cpu
  columns:
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: threeway_epe.three_way, label: 3-way (m)}

variants:
  seflow_2:
    description: SeFlow, 2 frames (t, t+1)
    replace: {supervisor: {name: seflow, options: {}}}
    set: {model.options.num_frames: 2}
    paper: {bucketed_epe.dynamic.mean: 0.408, bucketed_epe.dynamic.car: 0.319,
            bucketed_epe.dynamic.other_vehicles: 0.412, bucketed_epe.dynamic.pedestrian: 0.369,
            bucketed_epe.dynamic.wheeled_vru: 0.531, threeway_epe.three_way: 0.0635}
  teflow_2:
    description: "TeFlow, 2 frames (pool: internal + t+1)"
    set: {model.options.num_frames: 2}
    paper: {bucketed_epe.dynamic.mean: 0.353, bucketed_epe.dynamic.car: 0.271,
            bucketed_epe.dynamic.other_vehicles: 0.389, bucketed_epe.dynamic.pedestrian: 0.329,
            bucketed_epe.dynamic.wheeled_vru: 0.424, threeway_epe.three_way: 0.0598}
  teflow_4:
    description: TeFlow, 4 frames
    set: {model.options.num_frames: 4}
    paper: {bucketed_epe.dynamic.mean: 0.283, bucketed_epe.dynamic.car: 0.204,
            bucketed_epe.dynamic.other_vehicles: 0.342, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0457}
  teflow_5:
    description: TeFlow, 5 frames (proposed)
    set: {model.options.num_frames: 5}
    paper: {bucketed_epe.dynamic.mean: 0.265, bucketed_epe.dynamic.car: 0.198,
            bucketed_epe.dynamic.other_vehicles: 0.275, bucketed_epe.dynamic.pedestrian: 0.295,
            bucketed_epe.dynamic.wheeled_vru: 0.293, threeway_epe.three_way: 0.0443}
  teflow_6:
    description: TeFlow, 6 frames
    set: {model.options.num_frames: 6}
    paper: {bucketed_epe.dynamic.mean: 0.269, bucketed_epe.dynamic.car: 0.197,
            bucketed_epe.dynamic.other_vehicles: 0.305, bucketed_epe.dynamic.pedestrian: 0.290,
            bucketed_epe.dynamic.wheeled_vru: 0.284, threeway_epe.three_way: 0.0455}
  teflow_8:
    description: TeFlow, 8 frames
    set: {model.options.num_frames: 8}
    paper: {bucketed_epe.dynamic.mean: 0.300, bucketed_epe.dynamic.car: 0.269,
            bucketed_epe.dynamic.other_vehicles: 0.336, bucketed_epe.dynamic.pedestrian: 0.273,
            bucketed_epe.dynamic.wheeled_vru: 0.321, threeway_epe.three_way: 0.0540}
