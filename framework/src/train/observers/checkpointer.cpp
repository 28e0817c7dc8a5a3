// Checkpointer: checkpoint.pt inside and after every epoch, model.pt at the end
// (teflow/train/observers.hpp).
#include <filesystem>

#include "teflow/train/observers.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {
namespace {

std::string CheckpointPath(const TrainContext& context) {
  return (std::filesystem::path(context.job.output_dir) / "checkpoint.pt").generic_string();
}

}  // namespace

TrainObserver::Decision Checkpointer::OnStep(TrainContext& context, const StepEvent& step) {
  const int64_t every = context.job.train.checkpoint_every();
  // The epoch's last step is checkpointed at the epoch end, after its validation.
  if (context.writer && every > 0 && step.step % every == 0 && !step.epoch_ends) {
    SaveCheckpoint(context.backbone,
                   context.optimizer,
                   context.progress,
                   context.job.config_yaml,
                   CheckpointPath(context));
  }
  return Decision::kContinue;
}

void Checkpointer::OnEpochEnd(TrainContext& context, const EpochEvent&) {
  if (!context.writer) return;
  SaveCheckpoint(context.backbone,
                 context.optimizer,
                 context.progress,
                 context.job.config_yaml,
                 CheckpointPath(context));
}

void Checkpointer::OnFinish(TrainContext& context) {
  if (!context.writer) return;
  SaveModelFile(context.backbone,
                record_,
                (std::filesystem::path(context.job.output_dir) / "model.pt").string());
}

}  // namespace teflow
