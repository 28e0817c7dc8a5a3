// teflow/train/train_observer.hpp — what the training loop (teflow/train/trainer.hpp) tells the
// code that watches it, in the style of Ceres's IterationCallback.
//
// The loop itself only composes batch → forward → supervise → step. Everything else a run does is
// an observer, called in the order installed:
//   OnStart     once, after the model, the optimizer and a resumed checkpoint are in place
//   OnStep      after every step (skipped and constant steps included); kStop ends training there,
//               as if train.max_steps were reached (the epoch end and OnFinish still run)
//   OnEpochEnd  after the last step of an epoch (and of the run), with progress.batches_done set
//               to the steps of the epoch; the loop times each observer's work under
//               EpochEndPart() in step_profile.json (empty, the default: under the next
//               observer's part)
//   OnFinish    once, after the last epoch end
// The standard observers (teflow/train/observers.hpp) write the logs, draw the curves and the
// progress bar, validate and keep the best model, and checkpoint; a test installs its own through
// TrainJob::observers (after the standard ones).
//
// Data-parallel: every rank calls every observer; an observer that writes files checks
// context.writer (rank 0). Validation is collective: every rank must run it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/train/checkpoint.hpp"

namespace torch::optim {
class Optimizer;
}

namespace teflow {

class Backbone;
class ProcessGroup;
class StepProfile;
struct TrainJob;

/// What the observers see of the run. `progress` is the loop's own: an observer may change only the
/// best-model fields (best_value, best_step, best_epoch), which the next checkpoint records.
struct TEFLOW_API TrainContext {
  const TrainJob& job;
  Backbone& backbone;
  torch::optim::Optimizer& optimizer;
  TrainProgress& progress;
  const StepProfile& profile;  ///< the steps of this call (a resumed run: those after the resume)
  ProcessGroup* group;         ///< nullptr = one process
  int world = 1;
  int rank = 0;
  bool writer = true;              ///< rank 0: writes files, scores validation, draws progress
  int64_t steps_per_epoch = 0;     ///< per rank, batch_size windows each
  int64_t total_steps = 0;         ///< min(steps_per_epoch · epochs, max_steps)
  int64_t resumed_from_step = -1;  ///< the checkpoint's step when resumed, −1 otherwise
  double seconds = 0;              ///< wall time since the loop started
};

/// One finished step.
struct TEFLOW_API StepEvent {
  enum class Outcome {
    kUpdated,   ///< backward and optimizer step
    kSkipped,   ///< a non-finite loss on some rank: no update
    kConstant,  ///< no term depended on the prediction: no gradient, no update
  };
  int64_t epoch = 0;  ///< 0-based
  int64_t step = 0;   ///< 1-based, over the run
  double lr = 0;
  double loss = 0;  ///< the total, mean over the ranks (NaN when skipped)
  std::vector<std::string> term_names;
  std::vector<double> term_values;  ///< this rank's terms, unweighted
  Outcome outcome = Outcome::kUpdated;
  bool epoch_ends = false;  ///< the last step of its epoch or of the run
};

struct TEFLOW_API EpochEvent {
  int64_t epoch = 0;  ///< 0-based
  bool last = false;  ///< the run ends after it
};

class TEFLOW_API TrainObserver {
 public:
  enum class Decision { kContinue, kStop };
  virtual ~TrainObserver();
  virtual void OnStart(TrainContext& context);
  virtual Decision OnStep(TrainContext& context, const StepEvent& step);
  virtual void OnEpochEnd(TrainContext& context, const EpochEvent& epoch);
  virtual void OnFinish(TrainContext& context);
  /// The step_profile.json part that this observer's OnEpochEnd counts under ("" = the next
  /// observer's).
  virtual std::string EpochEndPart() const;
};

}  // namespace teflow
