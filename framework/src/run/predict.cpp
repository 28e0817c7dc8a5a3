#include "teflow/run/predict.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <optional>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/tool_defaults.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {

PredictResult RunPredict(const PredictRequest& request) {
  PredictResult result;
  const ModelFile model_file(request.checkpoint);
  const std::optional<ModelRecord>& recorded = model_file.record();
  if (!recorded && request.fallback.name.empty()) {
    throw ConfigError(
        request.checkpoint +
        " records no backbone (written by an earlier teflow); name the experiment that trained it: "
        "--experiment EXP.yaml [--variant V] [--profile P]");
  }
  const ModelRecord& record = recorded ? *recorded : request.fallback;
  result.model = "backbone/" + record.name +
                 (recorded ? " (recorded in " : " (from the experiment; not recorded in ") +
                 request.checkpoint + ")";
  const std::shared_ptr<Backbone> backbone = Registry::Global().Create<Backbone>(
      record.name, record.options, request.checkpoint + ": model record");
  model_file.LoadWeightsInto(*backbone, "backbone/" + record.name + " with the recorded options");

  WindowOptions window = EvaluationWindows(WindowsFor(backbone->Needs(), SupervisorNeeds{}));
  // The run's windows may have been deeper (a supervisor that looks further back): the record says.
  window.history(std::max(window.history(), record.window_history));
  result.history = window.history();

  const DataSplit split = OpenDataSplit(request.data, request.split);
  result.data = split.description;
  std::string note;
  const std::vector<EvalFrame> frames =
      SplitEvalFrames(split, window.history(), request.first_frame, request.max_frames, &note);
  if (!note.empty()) {
    TEFLOW_LOG(kWarn) << "predict: " << note;
  }
  if (frames.empty()) {
    throw DataError(split.description + ": no frame has " + std::to_string(window.history()) +
                    " past frames and a next frame (the window of backbone/" + record.name + ")");
  }
  result.predicted = static_cast<int64_t>(frames.size());
  TEFLOW_LOG(kInfo) << "predict: " << result.model << " over " << frames.size() << " frame(s) of "
                    << split.description
                    << (request.out.empty() ? std::string() : " -> " + request.out + "/");
  EvalRequest eval;
  eval.frames = frames;
  eval.window = window;
  eval.metrics = request.metrics.empty() ? LoadToolDefaults().metrics : request.metrics;
  eval.label = "predict";
  eval.outputs.predictions_dir = request.out;
  eval.outputs.predict_unscored = true;
  eval.outputs.method_label = record.name;
  result.report = EvaluateBackbone(*backbone, eval);
  result.report.context.push_back({"checkpoint", request.checkpoint});
  result.report.context.push_back({"data", split.description});
  return result;
}

}  // namespace teflow
