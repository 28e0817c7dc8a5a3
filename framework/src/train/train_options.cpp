#include "teflow/train/train_options.hpp"

#include <string>

namespace teflow {

void SchedulerSection::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, step_size_ > 0, step_size, "step_size > 0");
  TEFLOW_REQUIRE(c, gamma_ > 0 && gamma_ <= 1, gamma, "0 < gamma <= 1");
  TEFLOW_REQUIRE(c, warmup_epochs_ >= 0, warmup_epochs, "warmup_epochs >= 0");
  TEFLOW_REQUIRE(
      c, min_lr_factor_ >= 0 && min_lr_factor_ <= 1, min_lr_factor, "0 <= min_lr_factor <= 1");
}

void ValidationSection::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, every_ >= 0, every, "every >= 0 (0 = never)");
  c.Require(!monitor_.empty(),
            "monitor",
            "''",
            "monitor is a metric key such as bucketed_epe.dynamic.mean");
  TEFLOW_REQUIRE(c, max_frames_ >= 0, max_frames, "max_frames >= 0 (0 = all)");
}

void AugmentSection::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, height_p_ >= 0 && height_p_ <= 1, height_p, "0 <= height_p <= 1");
  c.Require(height_range_.size() == 2 && height_range_[0] <= height_range_[1],
            "height_range",
            height_range_.size() == 2 ? "[" + std::to_string(height_range_[0]) + ", " +
                                            std::to_string(height_range_[1]) + "]"
                                      : std::to_string(height_range_.size()) + " values",
            "two values [low, high] with low <= high");
  TEFLOW_REQUIRE(c, flip_p_ >= 0 && flip_p_ <= 1, flip_p, "0 <= flip_p <= 1");
  TEFLOW_REQUIRE(c, jitter_sigma_ >= 0, jitter_sigma, "jitter_sigma >= 0 (0 = no jitter)");
  TEFLOW_REQUIRE(c, jitter_clip_ >= 0, jitter_clip, "jitter_clip >= 0");
}

void TrainSection::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, epochs_ >= 1, epochs, "epochs >= 1");
  TEFLOW_REQUIRE(c, batch_size_ >= 1, batch_size, "batch_size >= 1");
  TEFLOW_REQUIRE(c, lr_ > 0, lr, "lr > 0");
  TEFLOW_REQUIRE(c, grad_clip_ >= 0, grad_clip, "grad_clip >= 0 (0 = off)");
  TEFLOW_REQUIRE(c, max_steps_ >= 0, max_steps, "max_steps >= 0 (0 = no limit)");
  TEFLOW_REQUIRE(
      c, checkpoint_every_ >= 0, checkpoint_every, "checkpoint_every >= 0 (0 = per epoch)");
  TEFLOW_REQUIRE(c,
                 window_cache_mb_ >= 0,
                 window_cache_mb,
                 "window_cache_mb >= 0 (MiB of cached training windows; 0 = no cache)");
  c.Require(scheduler_.name() != "cosine" || scheduler_.warmup_epochs() < epochs_,
            "scheduler.warmup_epochs",
            scheduler_.warmup_epochs(),
            "warmup_epochs < epochs (" + std::to_string(epochs_) + ") for the cosine schedule");
}

}  // namespace teflow
