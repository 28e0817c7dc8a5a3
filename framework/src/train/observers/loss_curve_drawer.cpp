// LossCurveDrawer: loss.png after every epoch (teflow/train/observers.hpp).
#include <filesystem>

#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/trainer.hpp"
#include "teflow/viz/loss_curve.hpp"

namespace teflow {

void LossCurveDrawer::OnEpochEnd(TrainContext& context, const EpochEvent&) {
  if (!context.writer) return;
  const std::filesystem::path dir(context.job.output_dir);
  try {
    WriteLossCurve((dir / "metrics.csv").string(),
                   (dir / "validation.csv").string(),
                   context.job.train.validation().monitor(),
                   (dir / "loss.png").string(),
                   "train " + context.job.label);
  } catch (const Error& e) {  // a picture must never stop training
    TEFLOW_LOG(kWarn) << "train " << context.job.label << ": loss.png not drawn: " << e.what();
  }
}

}  // namespace teflow
