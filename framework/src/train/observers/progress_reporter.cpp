// ProgressReporter, StepProfileWriter and KillAtStep: what a person (or a test) watches of a run
// (teflow/train/observers.hpp).
#include <csignal>
#include <filesystem>
#include <sstream>

#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/step_profile.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {

ProgressReporter::ProgressReporter() = default;
ProgressReporter::~ProgressReporter() = default;

void ProgressReporter::OnStart(TrainContext& context) {
  ProgressBar::Options options;
  if (!context.writer) options.stream = nullptr;  // rank 0 draws the job's progress
  bar_ = std::make_unique<ProgressBar>(
      "train " + context.job.label, static_cast<long>(context.total_steps), options);
  if (context.progress.steps > 0)
    bar_->Advance(static_cast<long>(context.progress.steps), "resumed");
}

TrainObserver::Decision ProgressReporter::OnStep(TrainContext& context, const StepEvent& step) {
  std::ostringstream postfix;
  postfix.precision(4);
  postfix << "epoch " << step.epoch + 1 << "/" << context.job.train.epochs()
          << " loss=" << step.loss;
  bar_->Advance(1, postfix.str());
  return Decision::kContinue;
}

void ProgressReporter::OnFinish(TrainContext&) { bar_->Finish(); }

void StepProfileWriter::OnFinish(TrainContext& context) {
  if (!context.writer || context.profile.steps() == 0) return;
  WriteFileAtomically(
      (std::filesystem::path(context.job.output_dir) / "step_profile.json").string(),
      context.profile.Json());
  TEFLOW_LOG(kInfo) << "train " << context.job.label << ": " << context.profile.Summary()
                    << " (-> step_profile.json)";
}

TrainObserver::Decision KillAtStep::OnStep(TrainContext&, const StepEvent& step) {
  if (step.step == step_) std::raise(signal_);
  return Decision::kContinue;
}

}  // namespace teflow
