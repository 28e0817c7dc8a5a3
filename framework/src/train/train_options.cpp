#include "teflow/train/train_options.hpp"

#include <string>

namespace teflow {

void SchedulerSection::Validate(OptionsCheck& c) const {
  c.Require(step_size_ > 0, "step_size", step_size_, "step_size > 0");
  c.Require(gamma_ > 0 && gamma_ <= 1, "gamma", gamma_, "0 < gamma <= 1");
  c.Require(warmup_epochs_ >= 0, "warmup_epochs", warmup_epochs_, "warmup_epochs >= 0");
  c.Require(min_lr_factor_ >= 0 && min_lr_factor_ <= 1,
            "min_lr_factor",
            min_lr_factor_,
            "0 <= min_lr_factor <= 1");
}

void ValidationSection::Validate(OptionsCheck& c) const {
  c.Require(every_ >= 0, "every", every_, "every >= 0 (0 = never)");
  c.Require(!monitor_.empty(),
            "monitor",
            "''",
            "monitor is a metric key such as bucketed_epe.dynamic.mean");
  c.Require(max_frames_ >= 0, "max_frames", max_frames_, "max_frames >= 0 (0 = all)");
}

void AugmentSection::Validate(OptionsCheck& c) const {
  c.Require(height_p_ >= 0 && height_p_ <= 1, "height_p", height_p_, "0 <= height_p <= 1");
  c.Require(height_range_.size() == 2 && height_range_[0] <= height_range_[1],
            "height_range",
            height_range_.size() == 2 ? "[" + std::to_string(height_range_[0]) + ", " +
                                            std::to_string(height_range_[1]) + "]"
                                      : std::to_string(height_range_.size()) + " values",
            "two values [low, high] with low <= high");
  c.Require(flip_p_ >= 0 && flip_p_ <= 1, "flip_p", flip_p_, "0 <= flip_p <= 1");
  c.Require(jitter_sigma_ >= 0, "jitter_sigma", jitter_sigma_, "jitter_sigma >= 0 (0 = no jitter)");
  c.Require(jitter_clip_ >= 0, "jitter_clip", jitter_clip_, "jitter_clip >= 0");
}

void TrainSection::Validate(OptionsCheck& c) const {
  c.Require(epochs_ >= 1, "epochs", epochs_, "epochs >= 1");
  c.Require(batch_size_ >= 1, "batch_size", batch_size_, "batch_size >= 1");
  c.Require(lr_ > 0, "lr", lr_, "lr > 0");
  c.Require(grad_clip_ >= 0, "grad_clip", grad_clip_, "grad_clip >= 0 (0 = off)");
  c.Require(max_steps_ >= 0, "max_steps", max_steps_, "max_steps >= 0 (0 = no limit)");
  c.Require(checkpoint_every_ >= 0,
            "checkpoint_every",
            checkpoint_every_,
            "checkpoint_every >= 0 (0 = per epoch)");
  c.Require(scheduler_.name() != "cosine" || scheduler_.warmup_epochs() < epochs_,
            "scheduler.warmup_epochs",
            scheduler_.warmup_epochs(),
            "warmup_epochs < epochs (" + std::to_string(epochs_) + ") for the cosine schedule");
}

}  // namespace teflow
