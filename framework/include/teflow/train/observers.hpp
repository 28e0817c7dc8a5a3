// teflow/train/observers.hpp — the standard observers of the training loop
// (teflow/train/train_observer.hpp). Train() installs them in this order for every run; each writes
// into TrainJob::output_dir on rank 0 only, every file through a temporary name and a rename
// except the append-only logs.
//
//   MetricsLog          metrics.jsonl and metrics.csv: one line per step (epoch, step, lr, total
//                       and every term, seconds), flushed after each; on resume cut back to the
//                       checkpoint's step
//   ProgressReporter    the progress bar ("epoch e/E loss=…")
//   Validator           validation.csv and best.pt/best.json: scores the validation scenes after
//                       every train.validation.every epochs and after the last; keeps the lowest
//                       monitored value
//   Checkpointer        checkpoint.pt every train.checkpoint_every steps inside an epoch and after
//                       each epoch (teflow/train/checkpoint.hpp); model.pt at the end
//   LossCurveDrawer     loss.png, redrawn after every epoch (a failure to draw is a warning)
//   StepProfileWriter   step_profile.json and its one-line summary at the end
// and, for tests only:
//   KillAtStep          SIGKILL right after step N (no cleanup, as a crash or `kill -9`), or
//                       another signal (SIGTERM: a scheduler's stop, handled by the trainer)
#pragma once

#include <csignal>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/train/model_file.hpp"
#include "teflow/train/train_observer.hpp"

namespace teflow {

class ProgressBar;

/// Keeps the lines of a step log (metrics.jsonl; with `csv`, metrics.csv or validation.csv and its
/// header) that belong to steps <= `last_step`: a resumed run continues the log of its checkpoint.
TEFLOW_API void CutLogAfterStep(const std::string& file, int64_t last_step, bool csv);

class TEFLOW_API MetricsLog final : public TrainObserver {
 public:
  void OnStart(TrainContext& context) override;
  Decision OnStep(TrainContext& context, const StepEvent& step) override;

 private:
  std::ofstream jsonl_, csv_;
  bool csv_header_ = false;
};

class TEFLOW_API ProgressReporter final : public TrainObserver {
 public:
  ProgressReporter();
  ~ProgressReporter() override;
  void OnStart(TrainContext& context) override;
  Decision OnStep(TrainContext& context, const StepEvent& step) override;
  void OnFinish(TrainContext& context) override;

 private:
  std::unique_ptr<ProgressBar> bar_;
};

class TEFLOW_API Validator final : public TrainObserver {
 public:
  /// Checks that the validation metrics produce train.validation.monitor (ConfigError listing the
  /// keys they do produce otherwise) and selects the frames, before any step is spent.
  /// `record` is what best.pt records.
  Validator(const TrainJob& job, ModelRecord record);
  void OnStart(TrainContext& context) override;
  void OnEpochEnd(TrainContext& context, const EpochEvent& epoch) override;
  std::string EpochEndPart() const override { return "validation"; }
  /// Validations run by this call (not those before a resume).
  int64_t validations() const { return validations_; }

 private:
  bool enabled_ = false;
  ModelRecord record_;
  std::vector<EvalFrame> frames_;
  int64_t validations_ = 0;
};

class TEFLOW_API Checkpointer final : public TrainObserver {
 public:
  /// `record` is what model.pt records.
  explicit Checkpointer(ModelRecord record) : record_(std::move(record)) {}
  Decision OnStep(TrainContext& context, const StepEvent& step) override;
  void OnEpochEnd(TrainContext& context, const EpochEvent& epoch) override;
  void OnFinish(TrainContext& context) override;
  std::string EpochEndPart() const override { return "checkpoint"; }

 private:
  ModelRecord record_;
};

class TEFLOW_API LossCurveDrawer final : public TrainObserver {
 public:
  void OnEpochEnd(TrainContext& context, const EpochEvent& epoch) override;
  std::string EpochEndPart() const override { return "checkpoint"; }
};

class TEFLOW_API StepProfileWriter final : public TrainObserver {
 public:
  void OnFinish(TrainContext& context) override;
};

class TEFLOW_API KillAtStep final : public TrainObserver {
 public:
  explicit KillAtStep(int64_t step, int signal = SIGKILL) : step_(step), signal_(signal) {}
  Decision OnStep(TrainContext& context, const StepEvent& step) override;

 private:
  int64_t step_;
  int signal_;
};

}  // namespace teflow
