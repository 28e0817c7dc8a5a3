#include "teflow/eval/evaluate_backbone.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Ground truth beside the prediction, both as residual flow on one colour wheel.
void WriteBevPair(const Frame& frame, int64_t t, const torch::Tensor& pose_flow, const torch::Tensor& prediction,
                  const std::string& method, const fs::path& png) {
  BevOptions options;
  const std::string where = frame.scene + "  t " + std::to_string(t) + " (" + frame.key + ")";
  const Image truth = RenderBev(frame.points, frame.flow - pose_flow, frame.ground_mask, torch::Tensor(),
                                BevOptions(options).title(where + "  ground truth"));
  const Image predicted = RenderBev(frame.points, prediction - pose_flow, frame.ground_mask, torch::Tensor(),
                                    BevOptions(options).title(where + "  prediction: " + method));
  Image both(truth.width() + predicted.width() + 8, std::max(truth.height(), predicted.height()), {255, 255, 255});
  both.Paste(truth, 0, 0);
  both.Paste(predicted, truth.width() + 8, 0);
  fs::create_directories(png.parent_path());
  both.WritePng(png.string());
}

bool Contains(const std::vector<EvalFrame>& frames, const EvalFrame& f) {
  return std::any_of(frames.begin(), frames.end(), [&](const EvalFrame& g) { return g.scene == f.scene && g.t == f.t; });
}

}  // namespace

std::vector<EvalFrame> SpreadEvenly(const std::vector<EvalFrame>& frames, int64_t count) {
  if (count <= 0 || static_cast<int64_t>(frames.size()) <= count) return frames;
  std::vector<EvalFrame> spread;
  const double n = static_cast<double>(frames.size() - 1);
  for (int64_t i = 0; i < count; ++i) {
    const double at = count == 1 ? 0.0 : n * static_cast<double>(i) / static_cast<double>(count - 1);
    spread.push_back(frames[static_cast<std::size_t>(at + 0.5)]);
  }
  return spread;
}

std::vector<EvalFrame> EvalFrames(const std::vector<const Scene*>& scenes, int64_t history, int64_t max_frames) {
  std::vector<EvalFrame> all;
  for (const Scene* s : scenes)
    for (int64_t t : TargetFrames(s->size(), history)) all.push_back({s, t});
  return SpreadEvenly(all, max_frames);
}

std::vector<EvalFrame> ParseEvalFrames(const std::vector<std::string>& entries, const std::vector<const Scene*>& scenes,
                                       int64_t history, const std::string& what) {
  std::vector<EvalFrame> out;
  for (const std::string& entry : entries) {
    const std::size_t colon = entry.rfind(':');
    const std::string name = entry.substr(0, colon);
    const Scene* scene = nullptr;
    std::string names;
    for (const Scene* s : scenes) {
      if (s->name() == name) scene = s;
      names += (names.empty() ? "" : ", ") + s->name();
    }
    if (colon == std::string::npos || !scene) {
      throw ConfigError(what + ": '" + entry + "' names no evaluated scene; entries are SCENE:T with SCENE one of: " +
                        names);
    }
    const int64_t t = std::atoll(entry.c_str() + colon + 1);
    const std::vector<int64_t> valid = TargetFrames(scene->size(), history);
    if (valid.empty() || std::find(valid.begin(), valid.end(), t) == valid.end()) {
      throw ConfigError(what + ": '" + entry + "': frame " + std::to_string(t) + " is not evaluated in " + name +
                        (valid.empty() ? " (it has no target frame)"
                                       : "; evaluated frames are " + std::to_string(valid.front()) + ".." +
                                             std::to_string(valid.back())));
    }
    out.push_back({scene, t});
  }
  return out;
}

EvalReport EvaluateFlow(const ResidualFlowFn& model, const std::vector<EvalFrame>& frames, const WindowOptions& window,
                        const std::vector<MetricRequest>& metrics, const std::string& label, const EvalOutputs& outputs) {
  Evaluator evaluator(metrics);
  ProgressBar bar("eval " + label, static_cast<long>(frames.size()));
  double model_seconds = 0.0;
  int64_t model_calls = 0, iterations = 0;
  bool counted_iterations = false;
  // Predictions are written scene by scene: every frame of the scene, `prediction` where evaluated.
  const bool write = !outputs.predictions_dir.empty();
  std::vector<IndexEntry> index;
  const Scene* open_scene = nullptr;
  std::vector<Frame> scene_frames;
  const auto flush = [&]() {
    if (!write || !open_scene) return;
    WriteH5Scene((fs::path(outputs.predictions_dir) / (open_scene->name() + ".h5")).string(), scene_frames);
    scene_frames.clear();
  };
  if (write) fs::create_directories(outputs.predictions_dir);
  for (const EvalFrame& at : frames) {
    const Scene& scene = *at.scene;
    if (write && at.scene != open_scene) {
      flush();
      open_scene = at.scene;
      for (int64_t i = 0; i < scene.size(); ++i) scene_frames.push_back(scene.Read(i));
    }
    // When writing, the scene is already in memory: no second read of frames t and t+1.
    const auto t = static_cast<std::size_t>(at.t);
    const Frame frame = write ? scene_frames.at(t) : scene.Read(at.t);
    bar.Advance(1);
    if (!frame.flow.defined()) {
      evaluator.Note(scene.name() + ": frames without ground-truth flow are not evaluated");
      continue;
    }
    const torch::Tensor next_pose = write ? scene_frames.at(t + 1).pose : scene.Read(at.t + 1).pose;
    const Window built = BuildWindow(scene, at.t, window);
    int64_t steps = -1;
    const auto started = std::chrono::steady_clock::now();
    const torch::Tensor residual = model(built, steps).to(torch::kCPU, torch::kFloat32);
    model_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    ++model_calls;
    if (steps >= 0) {
      iterations += steps;
      counted_iterations = true;
    }
    if (residual.dim() != 2 || residual.size(1) != 3 || residual.size(0) != built.points.size(0)) {
      throw ShapeError("eval " + label + ": " + scene.name() + " frame " + std::to_string(at.t) + ": the model returned " +
                       c10::str(residual.sizes()) + " for " + std::to_string(built.points.size(0)) +
                       " points; expected [N, 3]");
    }
    const torch::Tensor pose_flow = PoseFlow(frame.points, frame.pose, next_pose).to(torch::kFloat32);
    torch::Tensor prediction = pose_flow.clone();
    prediction.index_add_(0, built.point_index, residual);
    evaluator.Add(frame, next_pose, prediction);
    if (write) {
      scene_frames[t].extra["prediction"] = prediction;
      index.push_back({scene.name(), frame.key});
    }
    if (!outputs.bev_dir.empty() && Contains(outputs.bev_frames, at)) {
      WriteBevPair(frame, at.t, pose_flow, prediction, outputs.method_label.empty() ? label : outputs.method_label,
                   fs::path(outputs.bev_dir) / (scene.name() + "_" + std::to_string(at.t) + ".png"));
    }
  }
  flush();
  if (write) WriteIndexPkl((fs::path(outputs.predictions_dir) / "index_eval.pkl").string(), index);
  bar.Finish();
  EvalReport report = evaluator.Report();
  if (model_calls > 0) {
    const double per_frame = model_seconds / static_cast<double>(model_calls);
    report.values.push_back({"runtime.seconds_per_frame", per_frame});
    report.values.push_back({"runtime.seconds_per_157_frames", 157.0 * per_frame});
    if (counted_iterations) {
      report.values.push_back(
          {"runtime.iterations_per_frame", static_cast<double>(iterations) / static_cast<double>(model_calls)});
    }
  }
  report.context.push_back({"evaluated", label});
  return report;
}

EvalReport EvaluateBackbone(Backbone& backbone, const std::vector<EvalFrame>& frames, const WindowOptions& window,
                            const std::vector<MetricRequest>& metrics, const std::string& label, const EvalOutputs& outputs) {
  backbone.eval();
  torch::NoGradGuard no_grad;
  const ResidualFlowFn forward = [&backbone](const Window& w, int64_t&) {
    Batch batch;
    batch.windows.push_back(w);
    return backbone.Forward(batch).front();
  };
  return EvaluateFlow(forward, frames, window, metrics, label, outputs);
}

EvalReport EvaluateBackbone(Backbone& backbone, const std::vector<const Scene*>& scenes, const WindowOptions& window,
                            const std::vector<MetricRequest>& metrics, const std::string& label) {
  return EvaluateBackbone(backbone, EvalFrames(scenes, window.history()), window, metrics, label);
}

}  // namespace teflow
