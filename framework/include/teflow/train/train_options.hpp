// teflow/train/train_options.hpp — the `train` section of an experiment (and its scheduler,
// validation and augmentation sub-sections): what the trainer (teflow/train/trainer.hpp) reads.
// The runner's experiment file (teflow/run/experiment.hpp) embeds it as ExperimentConfig::train().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"

namespace teflow {

struct TEFLOW_API SchedulerSection {
  TEFLOW_ARG(std::string, name) = "none";
  TEFLOW_ARG(std::int64_t, step_size) = 9;
  TEFLOW_ARG(double, gamma) = 0.5;
  TEFLOW_ARG(std::int64_t, warmup_epochs) = 1;
  TEFLOW_ARG(double, min_lr_factor) = 0.1;
  template <class V>
  void Visit(V& v) {
    v.Choice("name",
             name_,
             {"none", "step", "cosine"},
             "learning-rate schedule, set once per epoch (step: StepLR; cosine: OpenSceneFlow's "
             "WarmupCosLR)");
    TEFLOW_FIELD(v, step_size, "epochs between decays (step)");
    TEFLOW_FIELD(v, gamma, "decay factor (step)");
    TEFLOW_FIELD(v, warmup_epochs, "epochs of linear warm-up, lr*(e+1)/W (cosine)");
    TEFLOW_FIELD(v, min_lr_factor, "the cosine ends at min_lr_factor * lr (cosine; reference 0.1)");
  }
  void Validate(OptionsCheck& c) const;
};

/// Validation during training: the frames of `split` scored after every `every` epochs, the
/// checkpoint with the lowest `monitor` kept as best.pt. split `val` selects on the very scenes
/// the report scores; `select` on scenes of their own (data.select_scenes or data.select), so the
/// reported number is not the best of several looks at it.
struct TEFLOW_API ValidationSection {
  TEFLOW_ARG(std::int64_t, every) = 1;
  TEFLOW_ARG(std::string, monitor) = "bucketed_epe.dynamic.mean";
  TEFLOW_ARG(std::int64_t, max_frames) = 0;
  TEFLOW_ARG(std::string, split) = "val";
  template <class V>
  void Visit(V& v) {
    v.Choice("split",
             split_,
             {"val", "select"},
             "scenes best.pt is chosen on: val (the scored scenes) or select (scenes apart from "
             "them: data.select_scenes, or data.select)");
    TEFLOW_FIELD(
        v, every, "validate after every N epochs and after the last (0 = never; no best.pt)");
    TEFLOW_FIELD(v, monitor, "metric key whose lowest value selects best.pt");
    TEFLOW_FIELD(v, max_frames, "frames scored per validation, spread evenly (0 = all)");
  }
  void Validate(OptionsCheck& c) const;
};

/// Training-time augmentation of every window (OpenSceneFlow's `train_aug`: RandomHeight,
/// RandomFlip, RandomJitter, in that order; teflow/train/augment.hpp). Never applied to
/// validation, evaluation or the target measurement.
struct TEFLOW_API AugmentSection {
  TEFLOW_ARG(bool, enabled) = false;
  TEFLOW_ARG(double, height_p) = 0.8;
  TEFLOW_ARG(std::vector<double>, height_range) = {-0.5, 2.0};
  TEFLOW_ARG(double, flip_p) = 0.2;
  TEFLOW_ARG(double, jitter_sigma) = 0.01;
  TEFLOW_ARG(double, jitter_clip) = 0.05;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v,
        enabled,
        "augment the training windows (the reference trains TeFlow and DeltaFlow with it)");
    TEFLOW_FIELD(v,
                 height_p,
                 "probability of shifting every point of the window by h ~ U(height_range) in z");
    TEFLOW_FIELD(
        v, height_range, "[low, high] of the height shift, metres (reference: [-0.5, 2.0])");
    TEFLOW_FIELD(v, flip_p, "probability of mirroring x, and independently y (points and flows)");
    TEFLOW_FIELD(
        v, jitter_sigma, "sd of the per-point noise added to every frame's coordinates, metres");
    TEFLOW_FIELD(v, jitter_clip, "the noise is clipped to +-jitter_clip, metres");
  }
  void Validate(OptionsCheck& c) const;
};

struct TEFLOW_API TrainSection {
  TEFLOW_ARG(std::int64_t, epochs) = 3;
  TEFLOW_ARG(std::int64_t, batch_size) = 2;
  TEFLOW_ARG(double, lr) = 2e-3;
  TEFLOW_ARG(std::string, optimizer) = "adam";
  TEFLOW_ARG(SchedulerSection, scheduler) = {};
  TEFLOW_ARG(double, grad_clip) = 5.0;
  TEFLOW_ARG(std::int64_t, max_steps) = 0;
  TEFLOW_ARG(std::int64_t, seed) = 42069;
  TEFLOW_ARG(std::int64_t, checkpoint_every) = 50;
  TEFLOW_ARG(ValidationSection, validation) = {};
  TEFLOW_ARG(AugmentSection, augment) = {};
  TEFLOW_ARG(bool, sync_batch_norm) = false;
  TEFLOW_ARG(std::int64_t, window_cache_mb) = 4096;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, epochs, "passes over the training windows");
    TEFLOW_FIELD(v, batch_size, "windows per step");
    TEFLOW_FIELD(v, lr, "learning rate");
    v.Choice("optimizer", optimizer_, {"adam", "adamw"}, "optimizer");
    TEFLOW_FIELD(v, scheduler, "learning-rate schedule");
    TEFLOW_FIELD(v, grad_clip, "clip the global gradient L2 norm (0 = off)");
    TEFLOW_FIELD(v, max_steps, "stop after this many steps (0 = no limit)");
    TEFLOW_FIELD(v, seed, "seed of initialisation and shuffling");
    TEFLOW_FIELD(v,
                 checkpoint_every,
                 "steps between checkpoints inside an epoch (0 = only at the end of each epoch)");
    TEFLOW_FIELD(v, validation, "validation during training and the best checkpoint");
    TEFLOW_FIELD(v, augment, "augmentation of the training windows");
    TEFLOW_FIELD(
        v,
        sync_batch_norm,
        "data-parallel: the batch-wide batch norms train with the statistics of every rank's "
        "windows "
        "(PyTorch's SyncBatchNorm; no effect on one process)");
    TEFLOW_FIELD(v,
                 window_cache_mb,
                 "MiB of built training windows kept for the later epochs (before augmentation, "
                 "which still runs on every draw; 0 = build every window on every draw)");
  }
  void Validate(OptionsCheck& c) const;
};

}  // namespace teflow
