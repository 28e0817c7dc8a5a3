// teflow/train/step_profile.hpp — where the wall time of the training steps goes.
//
// The trainer times each part of a step (building the windows, forward, supervision, backward,
// clipping + optimizer, logging) with a steady clock and adds it here; at the end of training the
// totals go to step_profile.json in the variant's folder and to the log, one share per part. On
// the CPU every LibTorch operation has finished when it returns, so the boundaries are exact; on a
// CUDA device the times are launch times unless the caller synchronises.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API StepProfile {
 public:
  struct Part {
    std::string name;
    double seconds = 0;
  };

  /// Adds `seconds` to the part `name` (created on first use, in that order).
  void Add(const std::string& name, double seconds);
  /// One more step measured.
  void CountStep() { ++steps_; }

  int64_t steps() const { return steps_; }
  const std::vector<Part>& parts() const { return parts_; }
  double TotalSeconds() const;
  /// The part's share of the total, 0 when nothing was measured.
  double Share(const std::string& name) const;

  /// {"steps": N, "seconds": S, "parts": [{"name", "seconds", "ms_per_step", "share"}, ...]}
  std::string Json() const;
  /// One line for the log: "864 steps, 0.412 s/step: window 4.1 %, forward 31.0 %, ...".
  std::string Summary() const;

 private:
  std::vector<Part> parts_;
  int64_t steps_ = 0;
};

/// Measures the time since the last Lap() (or construction) and adds it to a part.
class StepTimer {
 public:
  explicit StepTimer(StepProfile& profile)
      : profile_(profile), last_(std::chrono::steady_clock::now()) {}
  void Lap(const std::string& part) {
    const auto now = std::chrono::steady_clock::now();
    profile_.Add(part, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }

 private:
  StepProfile& profile_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace teflow
