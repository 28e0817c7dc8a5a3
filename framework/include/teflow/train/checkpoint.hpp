// teflow/train/checkpoint.hpp — checkpoint.pt: everything needed to continue a training run at the
// step it was written.
//
// The file is a LibTorch archive with the keys
//   config        string: the resolved configuration the run was started under (TrainJob)
//   model         archive: the backbone's parameters and buffers
//   optimizer     archive: the optimizer's state (Adam moments, step counts)
//   epoch, batches_done, steps, skipped, constant, epoch_steps, best_step, best_epoch,
//   global_batch  [] int64 scalars (TrainProgress below)
//   epoch_loss, best_value  [] float64 scalars
//   cpu_rng_state LibTorch's default CPU generator state ([N] uint8)
// written through a temporary name and a rename (SaveArchiveAtomically), so a crash never leaves
// half a checkpoint. Checkpoints written before a key existed load with its default.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "teflow/core/export.hpp"

namespace torch::optim {
class Optimizer;
}

namespace teflow {

class Backbone;

/// Where a training run stands: everything a checkpoint holds besides the model and the optimizer.
struct TEFLOW_API TrainProgress {
  int64_t epoch = 0;         ///< epoch in progress (0-based)
  int64_t batches_done = 0;  ///< batches of that epoch finished (== steps per epoch: it is done)
  int64_t steps = 0;         ///< steps finished over the whole run
  int64_t skipped = 0;       ///< steps skipped for a non-finite loss
  int64_t constant = 0;      ///< steps whose loss did not depend on the prediction
  double epoch_loss = 0;     ///< sum of the finite losses of the epoch in progress
  int64_t epoch_steps = 0;   ///< how many steps that sum holds
  double best_value = std::numeric_limits<double>::quiet_NaN();  ///< best.pt's monitored value
  int64_t best_step = -1, best_epoch = -1;
  /// Windows per step over all ranks (0: a checkpoint from before it was recorded).
  int64_t global_batch = 0;
};

/// Writes checkpoint.pt (atomically) with LibTorch's current CPU generator state.
TEFLOW_API void SaveCheckpoint(Backbone& backbone,
                               torch::optim::Optimizer& optimizer,
                               const TrainProgress& progress,
                               const std::string& config,
                               const std::string& path);

/// Loads a checkpoint into `backbone` and `optimizer`, restores the CPU generator state and returns
/// the progress. Throws DataError naming the file when it is not a readable checkpoint, and
/// ConfigError naming the first differing line when `config` is not empty and differs from the one
/// recorded (the train section's batch_size line is left out of that comparison when the checkpoint
/// records its global batch: the caller checks ranks x batch size against that instead). A
/// checkpoint without batches_done (written at the end of an epoch only) reports the epoch done.
TEFLOW_API TrainProgress LoadCheckpoint(Backbone& backbone,
                                        torch::optim::Optimizer& optimizer,
                                        const std::string& config,
                                        const std::string& path);

}  // namespace teflow
