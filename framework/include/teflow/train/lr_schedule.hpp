// teflow/train/lr_schedule.hpp — the learning rate of each epoch, as train.scheduler names it.
//
// The rate is set once per epoch e (0-based), as Lightning steps the reference's schedulers:
//   none    lr
//   step    lr · gamma^⌊e / step_size⌋                                   (torch's StepLR)
//   cosine  lr·(e+1)/W for e < W, then
//           min_lr + ½(lr − min_lr)(1 + cos(π(e − W)/(E − W))), min_lr = min_lr_factor·lr
//           (OpenSceneFlow's WarmupCosLR; W = warmup_epochs, E = epochs)
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/train/train_options.hpp"

namespace teflow {

class TEFLOW_API LearningRateSchedule {
 public:
  virtual ~LearningRateSchedule();
  /// The learning rate of `epoch` (0-based).
  virtual double At(int64_t epoch) const = 0;
};

/// The names MakeSchedule accepts (train.scheduler.name), in the order errors list them.
TEFLOW_API const std::vector<std::string>& ScheduleNames();

/// Throws ConfigError naming train.scheduler.name and the accepted names for an unknown one.
TEFLOW_API std::unique_ptr<LearningRateSchedule> MakeSchedule(const TrainSection& train);

/// MakeSchedule(train)->At(epoch).
TEFLOW_API double LearningRate(const TrainSection& train, int64_t epoch);

}  // namespace teflow
