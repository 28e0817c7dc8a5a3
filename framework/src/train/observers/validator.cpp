// Validator: validation.csv, best.pt and best.json (teflow/train/observers.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/dist/gradient_averager.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// One line of validation.csv: epoch, step and every metric value (header on the first line).
void AppendValidation(const fs::path& path, const EvalReport& report, int64_t epoch, int64_t step) {
  std::ostringstream out;
  if (!fs::exists(path) || fs::file_size(path) == 0) {
    out << "epoch,step";
    for (const MetricValue& m : report.values) out << "," << m.key;
    out << "\n";
  }
  out << epoch << "," << step;
  for (const MetricValue& m : report.values) out << "," << ShortestDouble(m.value);
  out << "\n";
  AppendToFile(path.string(), out.str());
}

void WriteBest(Backbone& backbone,
               const ModelRecord& record,
               const fs::path& dir,
               const std::string& monitor,
               const TrainProgress& p) {
  SaveModelFile(backbone, record, (dir / "best.pt").string());
  WriteFileAtomically((dir / "best.json").string(),
                      "{\"monitor\": " + JsonString(monitor) +
                          ", \"value\": " + JsonNumber(p.best_value) +
                          ", \"epoch\": " + std::to_string(p.best_epoch) +
                          ", \"step\": " + std::to_string(p.best_step) + "}\n");
}

}  // namespace

Validator::Validator(const TrainJob& job, ModelRecord record) : record_(std::move(record)) {
  const ValidationSection& val = job.train.validation();
  enabled_ = val.every() > 0 && !job.validation_scenes.empty();
  if (!enabled_) return;
  // The monitored key must exist before an epoch is spent finding out that it does not.
  const EvalReport probe = Evaluator(job.validation_metrics).Report();
  if (std::none_of(probe.values.begin(), probe.values.end(), [&](const MetricValue& m) {
        return m.key == val.monitor();
      })) {
    std::string keys;
    for (const MetricValue& m : probe.values) keys += (keys.empty() ? "" : ", ") + m.key;
    throw ConfigError("train.validation.monitor: '" + val.monitor() +
                      "' is not a value of the validation metrics; " + "available: " + keys);
  }
  frames_ = EvalFrames(job.validation_scenes, job.validation_window.history(), val.max_frames());
}

void Validator::OnStart(TrainContext& context) {
  if (!context.writer) return;
  const fs::path dir(context.job.output_dir);
  if (context.resumed_from_step >= 0) {
    CutLogAfterStep((dir / "validation.csv").string(), context.progress.steps, true);
  } else {  // a fresh run never shows a best model of an earlier one
    fs::remove(dir / "validation.csv");
    fs::remove(dir / "best.pt");
    fs::remove(dir / "best.json");
  }
}

void Validator::OnEpochEnd(TrainContext& context, const EpochEvent& epoch) {
  const TrainJob& job = context.job;
  const ValidationSection& val = job.train.validation();
  if (!enabled_ || ((epoch.epoch + 1) % val.every() != 0 && !epoch.last)) return;
  ProcessGroup* const group = context.group;
  if (group)
    BroadcastFromRankZero(context.backbone, *group);  // every rank validates rank 0's model
  EvalRequest request;
  request.frames = frames_;
  request.window = job.validation_window;
  request.metrics = job.validation_metrics;
  request.label = job.label + " validation";
  request.group = group;
  EvalReport report = EvaluateBackbone(context.backbone, request);
  context.backbone.train();
  if (context.writer) {
    // validation.csv logs quality only: wall times (runtime.*) differ between identical runs, and a
    // resumed run must log exactly the values of an uninterrupted one.
    report.values.erase(
        std::remove_if(report.values.begin(),
                       report.values.end(),
                       [](const MetricValue& m) { return m.key.rfind("runtime.", 0) == 0; }),
        report.values.end());
    ++validations_;
    TrainProgress& p = context.progress;
    const double value = report.Value(val.monitor());
    const fs::path dir(job.output_dir);
    AppendValidation(dir / "validation.csv", report, epoch.epoch, p.steps);
    const bool better =
        std::isfinite(value) && (!std::isfinite(p.best_value) || value < p.best_value);
    TEFLOW_LOG(kInfo) << "train " << job.label << ": validation after epoch " << epoch.epoch + 1
                      << " (step " << p.steps << ", " << report.frames << " frames"
                      << (group ? " shared by " + std::to_string(context.world) + " ranks" : "")
                      << "): " << val.monitor() << " = " << ShortestDouble(value)
                      << (better ? " (best so far -> best.pt)" : "");
    if (better) {
      p.best_value = value;
      p.best_step = p.steps;
      p.best_epoch = epoch.epoch;
      WriteBest(context.backbone, record_, dir, val.monitor(), p);
    }
  }
  if (group) group->Barrier(kStageWait);  // the others wait while rank 0 writes best.pt
}

}  // namespace teflow
