# The feed-forward rows of tab:big_av2 on one backbone: ZeroFlow's distillation of a teacher's flows,
# SeFlow (two frames), SeFlow++ (three) and TeFlow (five, the paper-literal options), all training
# DeltaFlow at its size for the profile. These were compare_baselines' rows until 2026-12-24 (issue
# 42), when that file moved each method onto its published network; they stay here because the
# paper compares methods on one backbone too (tab:frame: SeFlow and TeFlow on DeltaFlow), and so
# that results measured before can be re-run as they were. The paper's numbers are those of the
# published networks (tab:big_av2), shown beside the DeltaFlow rows for reference.
#   teflow-run experiments/compare_baselines_deltaflow.yaml [--profile baselines|smoke|cpu|paper]
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: compare_baselines_deltaflow
  title: The feed-forward baselines of tab:big_av2 on the DeltaFlow backbone (ZeroFlow, SeFlow, SeFlow++, TeFlow)
  paper_table: tab:big_av2
  description: >
    The same data, evaluator and backbone (DeltaFlow, at its size for the profile) for every row;
    only the supervision and the number of frames differ. Paper numbers: Argoverse 2 test
    leaderboard, of the published networks (FastFlow3D, DeFlow, DeFlow++, DeltaFlow); Three-way EPE
    converted from cm to m, runtime per sequence (about 157 frames, the paper's GPUs) in seconds.
    The runtime column here is 157 times the measured mean seconds per frame of the model call
    alone (this machine, CPU).
  reference_variant: teflow
  default_profile: baselines
  columns:
    - {key: threeway_epe.three_way, label: 3-way}
    - {key: threeway_epe.epe_fd, label: FD}
    - {key: threeway_epe.epe_fs, label: FS}
    - {key: threeway_epe.epe_bs, label: BS}
    - {key: bucketed_epe.dynamic.mean, label: Mean}
    - {key: bucketed_epe.dynamic.car, label: CAR}
    - {key: bucketed_epe.dynamic.other_vehicles, label: OTHER}
    - {key: bucketed_epe.dynamic.pedestrian, label: PED.}
    - {key: bucketed_epe.dynamic.wheeled_vru, label: VRU}
    - {key: runtime.seconds_per_frame, label: s/frame}
    - {key: runtime.seconds_per_157_frames, label: s/seq}

profiles:
  baselines:                      # the cpu profile (base/profiles.yaml), every row on 8 val frames
    extends: cpu
    eval.max_frames: 8
    eval.first_frame: 3           # TeFlow's history: every row scores the same 8 frames

variants:
  zeroflow:
    description: >-
      ZeroFlow-style distillation (ICLR 2024): DeltaFlow, 2 frames, trained on a teacher's flows of
      the train split (segmenter/teacher_flow + supervisor/pseudo_labels); the teacher is ICP-Flow
      on the cpu-sized profiles (0.13 s per frame here) and NSFP on the paper profile, as ZeroFlow
      distils NSFP (27 s per frame here: 2.3 h for the baselines profile's 312 train frames)
    replace:
      supervisor: {name: pseudo_labels, options: {key: teacher}}
      labels:
        chain:
          - name: teacher_flow
            options: {key: teacher, solver: {name: icpflow, options: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}}}
    set: {model.options.num_frames: 2}
    profiles:
      paper:
        labels.chain: [{name: teacher_flow, options: {key: teacher, solver: {name: nsfp}}}]
    paper: {threeway_epe.three_way: 0.0494, threeway_epe.epe_fd: 0.1177, threeway_epe.epe_fs: 0.0174,
            threeway_epe.epe_bs: 0.0131, bucketed_epe.dynamic.mean: 0.439, bucketed_epe.dynamic.car: 0.238,
            bucketed_epe.dynamic.other_vehicles: 0.258, bucketed_epe.dynamic.pedestrian: 0.808,
            bucketed_epe.dynamic.wheeled_vru: 0.452, runtime.seconds_per_157_frames: 5.4}
  seflow:
    description: SeFlow (ECCV 2024), 2 frames
    replace: {supervisor: {name: seflow, options: {}}}
    set: {model.options.num_frames: 2}
    paper: {threeway_epe.three_way: 0.0486, threeway_epe.epe_fd: 0.1214, threeway_epe.epe_fs: 0.0184,
            threeway_epe.epe_bs: 0.0060, bucketed_epe.dynamic.mean: 0.309, bucketed_epe.dynamic.car: 0.214,
            bucketed_epe.dynamic.other_vehicles: 0.291, bucketed_epe.dynamic.pedestrian: 0.464,
            bucketed_epe.dynamic.wheeled_vru: 0.265, runtime.seconds_per_157_frames: 7.2}
  seflowpp:
    description: SeFlow++ (HiMo), 3 frames, on its own labels (seflowpp_auto)
    replace:
      supervisor: {name: seflowpp, options: {}}
      labels:
        chain:
          - {name: dufomap, options: {resolution: 0.15, d_s: 0.2, d_p: 1}}
          - {name: hdbscan, options: {input: non_ground, min_cluster_size: 20, cluster_selection_epsilon: 0.7, alpha: 1.1}}
          - {name: seflowpp_auto}
    set: {model.options.num_frames: 3}
    paper: {threeway_epe.three_way: 0.0440, threeway_epe.epe_fd: 0.1099, threeway_epe.epe_fs: 0.0144,
            threeway_epe.epe_bs: 0.0079, bucketed_epe.dynamic.mean: 0.264, bucketed_epe.dynamic.car: 0.209,
            bucketed_epe.dynamic.other_vehicles: 0.272, bucketed_epe.dynamic.pedestrian: 0.367,
            bucketed_epe.dynamic.wheeled_vru: 0.210, runtime.seconds_per_157_frames: 10}
  teflow:
    description: TeFlow, 5 frames (proposed)
    paper: {threeway_epe.three_way: 0.0357, threeway_epe.epe_fd: 0.0853, threeway_epe.epe_fs: 0.0149,
            threeway_epe.epe_bs: 0.0070, bucketed_epe.dynamic.mean: 0.205, bucketed_epe.dynamic.car: 0.163,
            bucketed_epe.dynamic.other_vehicles: 0.227, bucketed_epe.dynamic.pedestrian: 0.253,
            bucketed_epe.dynamic.wheeled_vru: 0.177, runtime.seconds_per_157_frames: 8}

