# Profiles scale one experiment to the machine. Each entry is a dotted-path override applied over
# the experiment (before the variant's own `set` and the command line's --set).
profiles:
  smoke:                          # CI and quick checks: seconds per variant
    data.source: synth:smoke
    data.train_scenes: 2
    data.val_scenes: 1
    data.frames_per_scene: 8
    train.epochs: 1
    train.batch_size: 1
    train.max_steps: 4
    model.options.voxel_size: [0.6, 0.6, 0.375]   # z: 16 voxels, the least four stride-2 levels keep
    model.options.point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]
    model.options.planes: [4, 8, 8, 8, 8, 8, 8, 8, 8, 4]
  cpu:                            # the main job on a 2-core laptop: minutes per variant
    data.source: synth:cpu
    data.train_scenes: 24         # scenes 0-23; 24 scenes learn more than 16 or 32 in the budget (docs/experiments.md)
    data.val_scenes: 12           # scenes 24-35, scored; two of them hold moving large vehicles (OTHER)
    data.select_scenes: 2         # scenes 36-37: best.pt is chosen here, apart from the scored scenes
    data.frames_per_scene: 40
    train.epochs: 5               # 2160 steps of batch 2
    train.scheduler.step_size: 3  # the lr halves for the last two epochs
    train.validation.split: select
    model.options.voxel_size: [0.3, 0.3, 0.3]
    model.options.point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
    model.options.planes: [8, 16, 32, 32, 32, 32, 32, 32, 16, 8]
  paper:                          # the paper's settings: 512 x 512 x 40 voxels, full widths, 15 epochs
    data.source: synth:av2
    data.train_scenes: 700
    data.val_scenes: 150
    data.frames_per_scene: 150
    train.epochs: 15
    train.batch_size: 20
    model.options.voxel_size: [0.15, 0.15, 0.15]
    model.options.point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
    model.options.planes: [16, 32, 64, 128, 256, 256, 128, 64, 32, 16]
