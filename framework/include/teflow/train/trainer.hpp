// teflow/train/trainer.hpp — trains a backbone with a supervisor over the windows of a set of
// (labelled) scenes.
//
// Samples: every (scene, t) with t in TargetFrames(size, history), shuffled per epoch with a
// generator seeded by (seed, epoch). Per step: a batch of `batch_size` windows, the backbone's
// residual flow, the supervisor's terms, Σ weight·term, backward, gradient-norm clipping, the
// optimizer step (Adam or AdamW). A non-finite loss skips the step (as the reference skips NaN
// loss items) and is counted. The step scheduler multiplies lr by gamma every step_size epochs.
// Writes into `output_dir`: metrics.jsonl and metrics.csv (one line per step: epoch, step, lr,
// total and every term, seconds), checkpoint.pt after each epoch (model + optimizer, written to
// a temporary file and renamed) and model.pt at the end.
//
// Fault injection for the resume test: with TEFLOW_FAULT_KILL_AT_STEP=N in the environment the
// process sends itself SIGKILL right after step N (no cleanup, as a crash or `kill -9`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/types.h>

#include "teflow/api/backbone.hpp"
#include "teflow/api/supervisor.hpp"
#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

struct TEFLOW_API TrainJob {
  std::string label;                 ///< shown by the progress bar (the variant's name)
  std::vector<const Scene*> scenes;  ///< training scenes, labels attached when the supervisor needs them
  WindowOptions window;              ///< history, range, ground removal
  TrainSection train;
  std::string output_dir;
  /// Continue from output_dir/checkpoint.pt when it exists: model, optimizer and step counter of
  /// the last finished epoch; the metrics logs are cut back to that step. Because the shuffle of
  /// an epoch depends only on (seed, epoch), the result equals an uninterrupted run (test).
  bool resume = false;
};

struct TEFLOW_API TrainResult {
  int64_t steps = 0;
  int64_t resumed_from_step = -1;  ///< the checkpoint's step when resumed, −1 otherwise
  int64_t skipped_steps = 0;  ///< non-finite loss
  int64_t constant_steps = 0;  ///< the loss did not depend on the prediction (no gradient; no update)
  double seconds = 0;
  double last_loss = 0;       ///< mean total loss of the last epoch's steps
};

/// Throws DataError when no scene has a target frame, ConfigError for an unknown optimizer.
TEFLOW_API TrainResult Train(Backbone& backbone, Supervisor& supervisor, const TrainJob& job);

/// The window options a backbone and a supervisor need together: history = the deepest past frame
/// either asks for; `range` = the backbone's point_cloud_range option when it has one.
TEFLOW_API WindowOptions WindowsFor(const BackboneNeeds& backbone, const SupervisorNeeds& supervisor,
                                    const std::vector<double>& range);

/// A backbone's `point_cloud_range` option ([xmin, ymin, zmin, xmax, ymax, zmax]), empty when absent.
TEFLOW_API std::vector<double> PointCloudRange(const ConfigNode& model_options);

}  // namespace teflow
