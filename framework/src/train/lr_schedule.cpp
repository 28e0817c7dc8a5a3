#include "teflow/train/lr_schedule.hpp"

#include <algorithm>
#include <cmath>

#include "teflow/core/named_factory.hpp"

namespace teflow {
namespace {

class Constant final : public LearningRateSchedule {
 public:
  explicit Constant(double lr) : lr_(lr) {}
  double At(int64_t) const override { return lr_; }

 private:
  double lr_;
};

class Step final : public LearningRateSchedule {
 public:
  Step(double lr, int64_t step_size, double gamma)
      : lr_(lr), step_size_(std::max<int64_t>(1, step_size)), gamma_(gamma) {}
  double At(int64_t epoch) const override {
    return lr_ * std::pow(gamma_, static_cast<double>(epoch / step_size_));
  }

 private:
  double lr_;
  int64_t step_size_;
  double gamma_;
};

class WarmupCosine final : public LearningRateSchedule {
 public:
  WarmupCosine(double lr, int64_t warmup, double min_lr_factor, int64_t epochs)
      : lr_(lr),
        warmup_(warmup),
        min_lr_(min_lr_factor * lr),
        span_(static_cast<double>(std::max<int64_t>(1, epochs - warmup))) {}
  double At(int64_t epoch) const override {
    if (epoch < warmup_) return lr_ * static_cast<double>(epoch + 1) / static_cast<double>(warmup_);
    return min_lr_ + 0.5 * (lr_ - min_lr_) *
                         (1.0 + std::cos(M_PI * static_cast<double>(epoch - warmup_) / span_));
  }

 private:
  double lr_;
  int64_t warmup_;
  double min_lr_;
  double span_;
};

using Factory = NamedFactory<LearningRateSchedule, const TrainSection&>;

const Factory& Schedules() {
  static const Factory factory(
      "train.scheduler.name",
      {{"none", [](const TrainSection& t) { return std::make_unique<Constant>(t.lr()); }},
       {"step",
        [](const TrainSection& t) {
          return std::make_unique<Step>(t.lr(), t.scheduler().step_size(), t.scheduler().gamma());
        }},
       {"cosine", [](const TrainSection& t) {
          const SchedulerSection& s = t.scheduler();
          return std::make_unique<WarmupCosine>(
              t.lr(), s.warmup_epochs(), s.min_lr_factor(), t.epochs());
        }}});
  return factory;
}

}  // namespace

LearningRateSchedule::~LearningRateSchedule() = default;

const std::vector<std::string>& ScheduleNames() { return Schedules().names(); }

std::unique_ptr<LearningRateSchedule> MakeSchedule(const TrainSection& train) {
  return Schedules().Make(train.scheduler().name(), train);
}

double LearningRate(const TrainSection& train, int64_t epoch) {
  return MakeSchedule(train)->At(epoch);
}

}  // namespace teflow
