# Shared by every experiment: the label chain, the paper's TeFlow training recipe and the metrics.
# Values follow the reference implementation (OpenSceneFlow's TeFlow run; docs/references.md) unless a comment says otherwise;
# the profiles in base/profiles.yaml scale them for the machine at hand.
runtime:
  threads: 0              # LibTorch intra-op threads; 0 = all cores
  device: cpu             # cpu | cuda | cuda:N (needs a CUDA build of LibTorch)
  output_dir: runs

data:
  source: synth:cpu       # synth:<preset> | h5:<folder> | kitti:<folder>
  cache_dir: cache

# Self-supervised labels, always from the project's own chain (never ground truth).
labels:
  chain:
    - name: dufomap       # dynamic-point mask (OpenSceneFlow's training-label settings)
      options: {resolution: 0.15, d_s: 0.2, d_p: 1}
    - name: hdbscan       # clusters of the dynamic points
      options: {min_cluster_size: 20, cluster_selection_epsilon: 0.7}

train:
  epochs: 15
  batch_size: 2
  lr: 2.0e-3
  optimizer: adam
  scheduler: {name: step, step_size: 9, gamma: 0.5}
  grad_clip: 5.0
  seed: 42069
  augment:                # OpenSceneFlow's train_aug (the reference trains TeFlow and DeltaFlow with it):
    enabled: true         # supervised cpu profile, seed 42069, batch 1: 0.911 with it, 1.016 without (docs/experiments.md)

eval:
  split: val
  metrics:
    - name: threeway_epe
    - name: bucketed_epe
