# Comparison with the baselines of tab:big_av2 that teflow implements, each on its own network or
# solver: the ego-motion flow, the optimisation baselines (FastNSF, NSFP, ICP-Flow: solver plugins
# fitted per frame pair at test time, no training stage), ZeroFlow (a teacher's flows distilled into
# FastFlow3D; the paper's teacher is NSFP, here ICP-Flow except on the paper profile), SemanticFlow
# on its own network (two frames; its masks reach its loss as the backbone's extra output), SeFlow
# on DeFlow (two), VoteFlow on its own network (two), SeFlow++ on DeFlow++ (three) and TeFlow on
# DeltaFlow (five) with the main job's recipe, and the paper-literal TeFlow as its own row. The
# same feed-forward methods on one backbone (DeltaFlow), as the paper's tab:frame compares them:
# compare_baselines_deltaflow.yaml.
#   teflow-run experiments/compare_baselines.yaml [--profile baselines|smoke|cpu|paper]
# The `baselines` profile extends the cpu profile (its data, training and each model's cpu size)
# with 4 epochs instead of 6, and scores every row on the same 8 val frames (t >= 3, spread evenly
# over the val scenes), so the solvers (minutes per frame on 2 cores) fit beside the learned rows
# in under an hour (timings: docs/experiments.md).
extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/profiles.yaml]

experiment:
  name: compare_baselines
  title: Baselines of tab:big_av2 on their own networks (ego-motion, FastNSF, NSFP, ICP-Flow, ZeroFlow, SemanticFlow, SeFlow, VoteFlow, SeFlow++, TeFlow)
  paper_table: tab:big_av2
  description: >
    The same data and evaluator for every row; solvers fit each evaluated pair, the feed-forward
    rows train their published network (FastFlow3D, SemanticFlow's DeFlow, DeFlow, VoteFlow, DeFlow++,
    DeltaFlow) at its size for
    the profile, with their own supervisor and number of frames. Paper numbers:
    Argoverse 2 test leaderboard; Three-way EPE converted from cm to m, runtime per sequence
    (about 157 frames, the paper's GPUs) in seconds. The runtime column here is 157 times the
    measured mean seconds per frame of the model call alone (this machine, CPU).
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
    train.epochs: 4               # 1872 steps: the whole file within the hour on 2 cores (docs/experiments.md)
    train.scheduler.step_size: 3  # the lr halves for the last epoch
    eval.max_frames: 8
    eval.first_frame: 3           # TeFlow's history: every row scores the same 8 frames

variants:
  ego_motion:
    description: Ego-motion flow (zero residual)
    replace: {model: {name: ego_motion}}
    paper: {threeway_epe.three_way: 0.1813, threeway_epe.epe_fd: 0.5335, threeway_epe.epe_fs: 0.0103,
            threeway_epe.epe_bs: 0.0, bucketed_epe.dynamic.mean: 1.0, bucketed_epe.dynamic.car: 1.0,
            bucketed_epe.dynamic.other_vehicles: 1.0, bucketed_epe.dynamic.pedestrian: 1.0,
            bucketed_epe.dynamic.wheeled_vru: 1.0}
  fastnsf:
    description: FastNSF (ICCV 2023), 2 frames, fitted per pair
    replace: {model: {name: fastnsf}}   # its range (and smoke's 20 iterations): the solver's profile size
    paper: {threeway_epe.three_way: 0.1118, threeway_epe.epe_fd: 0.1634, threeway_epe.epe_fs: 0.0814,
            threeway_epe.epe_bs: 0.0907, bucketed_epe.dynamic.mean: 0.383, bucketed_epe.dynamic.car: 0.296,
            bucketed_epe.dynamic.other_vehicles: 0.413, bucketed_epe.dynamic.pedestrian: 0.500,
            bucketed_epe.dynamic.wheeled_vru: 0.322, runtime.seconds_per_157_frames: 720}
  nsfp:
    description: NSFP (NeurIPS 2021), 2 frames, fitted per pair
    replace: {model: {name: nsfp}}   # its range (and smoke's 20 iterations): the solver's profile size
    paper: {threeway_epe.three_way: 0.0606, threeway_epe.epe_fd: 0.1158, threeway_epe.epe_fs: 0.0316,
            threeway_epe.epe_bs: 0.0344, bucketed_epe.dynamic.mean: 0.422, bucketed_epe.dynamic.car: 0.251,
            bucketed_epe.dynamic.other_vehicles: 0.331, bucketed_epe.dynamic.pedestrian: 0.722,
            bucketed_epe.dynamic.wheeled_vru: 0.383, runtime.seconds_per_157_frames: 3600}
  icpflow:
    description: ICP-Flow (CVPR 2024), 2 frames, clusters registered per pair
    replace: {model: {name: icpflow}}   # its range: the solver's profile size
    paper: {threeway_epe.three_way: 0.0650, threeway_epe.epe_fd: 0.1369, threeway_epe.epe_fs: 0.0332,
            threeway_epe.epe_bs: 0.0250, bucketed_epe.dynamic.mean: 0.331, bucketed_epe.dynamic.car: 0.195,
            bucketed_epe.dynamic.other_vehicles: 0.331, bucketed_epe.dynamic.pedestrian: 0.435,
            bucketed_epe.dynamic.wheeled_vru: 0.363}
  zeroflow:
    description: >-
      ZeroFlow (ICLR 2024): FastFlow3D, 2 frames, trained on a teacher's flows of the train split
      (segmenter/teacher_flow + supervisor/pseudo_labels); the teacher is ICP-Flow on the
      cpu-sized profiles and NSFP on the paper profile, as ZeroFlow distils NSFP (NSFP fits a
      pair two orders of magnitude slower than ICP-Flow here: docs/experiments.md)
    replace:
      model: {name: fastflow3d}
      supervisor: {name: pseudo_labels, options: {key: teacher}}
      labels:
        chain:
          - name: teacher_flow
            options: {key: teacher, solver: {name: icpflow, options: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}}}
    profiles:
      paper:
        labels.chain: [{name: teacher_flow, options: {key: teacher, solver: {name: nsfp}}}]
    paper: {threeway_epe.three_way: 0.0494, threeway_epe.epe_fd: 0.1177, threeway_epe.epe_fs: 0.0174,
            threeway_epe.epe_bs: 0.0131, bucketed_epe.dynamic.mean: 0.439, bucketed_epe.dynamic.car: 0.238,
            bucketed_epe.dynamic.other_vehicles: 0.258, bucketed_epe.dynamic.pedestrian: 0.808,
            bucketed_epe.dynamic.wheeled_vru: 0.452, runtime.seconds_per_157_frames: 5.4}
  semanticflow:
    description: >-
      SemanticFlow on its own network (DeFlow with a mask head of 64 instance slots), 2 frames, 2
      GRU steps as its README's run, trained with its own loss (SeFlow's terms plus the rigid,
      smoothness and mask terms on the instance masks the backbone passes to the supervisor), with
      the profile's training like every row (at this budget its flow stays at zero; at its
      reference's lr 2e-4 it scores worse: docs/experiments.md)
    replace:
      model: {name: semanticflow, options: {num_iters: 2}}
      supervisor: {name: semanticflow, options: {}}
    paper: {threeway_epe.three_way: 0.0469, threeway_epe.epe_fd: 0.1226, threeway_epe.epe_fs: 0.0141,
            threeway_epe.epe_bs: 0.0040, bucketed_epe.dynamic.mean: 0.331, bucketed_epe.dynamic.car: 0.210,
            bucketed_epe.dynamic.other_vehicles: 0.310, bucketed_epe.dynamic.pedestrian: 0.524,
            bucketed_epe.dynamic.wheeled_vru: 0.279}
  seflow:
    description: SeFlow (ECCV 2024) on DeFlow, 2 frames, 2 GRU steps as its reference run
    replace:
      model: {name: deflow, options: {frames: 2, num_iters: 2}}
      supervisor: {name: seflow, options: {}}
    paper: {threeway_epe.three_way: 0.0486, threeway_epe.epe_fd: 0.1214, threeway_epe.epe_fs: 0.0184,
            threeway_epe.epe_bs: 0.0060, bucketed_epe.dynamic.mean: 0.309, bucketed_epe.dynamic.car: 0.214,
            bucketed_epe.dynamic.other_vehicles: 0.291, bucketed_epe.dynamic.pedestrian: 0.464,
            bucketed_epe.dynamic.wheeled_vru: 0.265, runtime.seconds_per_157_frames: 7.2}
  voteflow:
    description: VoteFlow (CVPR 2025) on its own network (FastFlow3D's pillar U-Net with Hough voting), 2 frames, trained with SeFlow's loss as its reference
    replace:
      model: {name: voteflow, options: {}}
      supervisor: {name: seflow, options: {}}
    paper: {threeway_epe.three_way: 0.0461, threeway_epe.epe_fd: 0.1144, threeway_epe.epe_fs: 0.0178,
            threeway_epe.epe_bs: 0.0060, bucketed_epe.dynamic.mean: 0.289, bucketed_epe.dynamic.car: 0.202,
            bucketed_epe.dynamic.other_vehicles: 0.288, bucketed_epe.dynamic.pedestrian: 0.417,
            bucketed_epe.dynamic.wheeled_vru: 0.249, runtime.seconds_per_157_frames: 13}
  seflowpp:
    description: SeFlow++ (HiMo) on DeFlow++, 3 frames, on its own labels (seflowpp_auto)
    replace:
      model: {name: deflow, options: {frames: 3, num_iters: 2}}
      supervisor: {name: seflowpp, options: {}}
      labels:
        chain:
          - {name: dufomap, options: {resolution: 0.15, d_s: 0.2, d_p: 1}}
          - {name: hdbscan, options: {input: non_ground, min_cluster_size: 20, cluster_selection_epsilon: 0.7, alpha: 1.1}}
          - {name: seflowpp_auto}
    paper: {threeway_epe.three_way: 0.0440, threeway_epe.epe_fd: 0.1099, threeway_epe.epe_fs: 0.0144,
            threeway_epe.epe_bs: 0.0079, bucketed_epe.dynamic.mean: 0.264, bucketed_epe.dynamic.car: 0.209,
            bucketed_epe.dynamic.other_vehicles: 0.272, bucketed_epe.dynamic.pedestrian: 0.367,
            bucketed_epe.dynamic.wheeled_vru: 0.210, runtime.seconds_per_157_frames: 10}
  teflow:
    description: >-
      TeFlow (proposed) on DeltaFlow, 5 frames, with the main job's recipe (the released code's
      options, base/teflow_released.yaml; docs/experiments.md says why)
    extends: [base/teflow_released.yaml]
    paper: {threeway_epe.three_way: 0.0357, threeway_epe.epe_fd: 0.0853, threeway_epe.epe_fs: 0.0149,
            threeway_epe.epe_bs: 0.0070, bucketed_epe.dynamic.mean: 0.205, bucketed_epe.dynamic.car: 0.163,
            bucketed_epe.dynamic.other_vehicles: 0.227, bucketed_epe.dynamic.pedestrian: 0.253,
            bucketed_epe.dynamic.wheeled_vru: 0.177, runtime.seconds_per_157_frames: 8}
  teflow_paper_equations:
    description: >-
      TeFlow on DeltaFlow, 5 frames, with the paper's equations (every experiment's default
      options): not the main job's recipe; the paper's TeFlow numbers are on the teflow row
