#include "teflow/eval/evaluate_backbone.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "teflow/core/error.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Ground truth beside the prediction, both as residual flow on one colour wheel.
void WriteBevPair(const Frame& frame,
                  int64_t t,
                  const torch::Tensor& pose_flow,
                  const torch::Tensor& prediction,
                  const std::string& method,
                  const fs::path& png) {
  BevOptions options;
  const std::string where = frame.scene + "  t " + std::to_string(t) + " (" + frame.key + ")";
  const Image truth = RenderBev(frame.points,
                                frame.flow - pose_flow,
                                frame.ground_mask,
                                torch::Tensor(),
                                BevOptions(options).title(where + "  ground truth"));
  const Image predicted = RenderBev(frame.points,
                                    prediction - pose_flow,
                                    frame.ground_mask,
                                    torch::Tensor(),
                                    BevOptions(options).title(where + "  prediction: " + method));
  Image both(truth.width() + predicted.width() + 8,
             std::max(truth.height(), predicted.height()),
             {255, 255, 255});
  both.Paste(truth, 0, 0);
  both.Paste(predicted, truth.width() + 8, 0);
  fs::create_directories(png.parent_path());
  both.WritePng(png.string());
}

bool Contains(const std::vector<EvalFrame>& frames, const EvalFrame& f) {
  return std::any_of(frames.begin(), frames.end(), [&](const EvalFrame& g) {
    return g.scene == f.scene && g.t == f.t;
  });
}

}  // namespace

std::vector<EvalFrame> SpreadEvenly(const std::vector<EvalFrame>& frames, int64_t count) {
  if (count <= 0 || static_cast<int64_t>(frames.size()) <= count) return frames;
  std::vector<EvalFrame> spread;
  const double n = static_cast<double>(frames.size() - 1);
  for (int64_t i = 0; i < count; ++i) {
    const double at =
        count == 1 ? 0.0 : n * static_cast<double>(i) / static_cast<double>(count - 1);
    spread.push_back(frames[static_cast<std::size_t>(at + 0.5)]);
  }
  return spread;
}

std::vector<EvalFrame> EvalFrames(const std::vector<const Scene*>& scenes,
                                  int64_t history,
                                  int64_t max_frames) {
  std::vector<EvalFrame> all;
  for (const Scene* s : scenes)
    for (int64_t t : TargetFrames(s->size(), history)) all.push_back({s, t});
  return SpreadEvenly(all, max_frames);
}

std::vector<EvalFrame> ParseEvalFrames(const std::vector<std::string>& entries,
                                       const std::vector<const Scene*>& scenes,
                                       int64_t history,
                                       const std::string& what) {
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
      throw ConfigError(
          what + ": '" + entry +
          "' names no evaluated scene; entries are SCENE:T with SCENE one of: " + names);
    }
    const int64_t t = std::atoll(entry.c_str() + colon + 1);
    const std::vector<int64_t> valid = TargetFrames(scene->size(), history);
    if (valid.empty() || std::find(valid.begin(), valid.end(), t) == valid.end()) {
      throw ConfigError(what + ": '" + entry + "': frame " + std::to_string(t) +
                        " is not evaluated in " + name +
                        (valid.empty() ? " (it has no target frame)"
                                       : "; evaluated frames are " + std::to_string(valid.front()) +
                                             ".." + std::to_string(valid.back())));
    }
    out.push_back({scene, t});
  }
  return out;
}

EvalReport EvaluateFlow(const ResidualFlowFn& model,
                        const std::vector<EvalFrame>& frames,
                        const WindowOptions& window,
                        const std::vector<MetricRequest>& metrics,
                        const std::string& label,
                        const EvalOutputs& outputs,
                        ProcessGroup* group) {
  const int world = group ? group->world_size() : 1, rank = group ? group->rank() : 0;
  const bool lead = rank == 0;  // scores, draws and writes
  Evaluator evaluator(metrics);
  ProgressBar::Options bar_options;
  if (!lead) bar_options.stream = nullptr;
  ProgressBar bar("eval " + label, static_cast<long>(frames.size()), bar_options);
  double model_seconds = 0.0;
  int64_t model_calls = 0, iterations = 0;
  bool counted_iterations = false;
  // Predictions are written scene by scene: every frame of the scene, `prediction` where evaluated.
  const bool write = lead && !outputs.predictions_dir.empty();
  std::vector<IndexEntry> index;
  const Scene* open_scene = nullptr;
  std::vector<Frame> scene_frames;
  const auto flush = [&]() {
    if (!write || !open_scene) return;
    WriteH5Scene((fs::path(outputs.predictions_dir) / (open_scene->name() + ".h5")).string(),
                 scene_frames);
    scene_frames.clear();
  };
  if (write) fs::create_directories(outputs.predictions_dir);
  // Whether the model runs on a frame: those with ground truth, and the others on request.
  const auto wanted = [&](const Frame& frame) {
    return frame.flow.defined() || outputs.predict_unscored;
  };
  // Frame t and the pose of t+1; when writing, from the scene already in memory (frames in order).
  const auto read = [&](const EvalFrame& at, Frame& frame, torch::Tensor& next_pose) {
    const Scene& scene = *at.scene;
    if (write && at.scene != open_scene) {
      flush();
      open_scene = at.scene;
      for (int64_t i = 0; i < scene.size(); ++i) scene_frames.push_back(scene.Read(i));
    }
    const auto t = static_cast<std::size_t>(at.t);
    frame = write ? scene_frames.at(t) : scene.Read(at.t);
    if (wanted(frame)) next_pose = write ? scene_frames.at(t + 1).pose : scene.Read(at.t + 1).pose;
  };
  // The model's absolute flow for every point of `frame` [N, 3] float32 (the pose flow where it
  // predicts nothing); `seconds` and `steps` of the call.
  const auto predict = [&](const EvalFrame& at,
                           const Frame& frame,
                           const torch::Tensor& next_pose,
                           double& seconds,
                           int64_t& steps) {
    const Window built = BuildWindow(*at.scene, at.t, window);
    const auto started = std::chrono::steady_clock::now();
    const torch::Tensor residual = model(built, steps).to(torch::kCPU, torch::kFloat32);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (residual.dim() != 2 || residual.size(1) != 3 || residual.size(0) != built.points.size(0)) {
      throw ShapeError("eval " + label + ": " + at.scene->name() + " frame " +
                       std::to_string(at.t) + ": the model returned " + c10::str(residual.sizes()) +
                       " for " + std::to_string(built.points.size(0)) + " points; expected [N, 3]");
    }
    torch::Tensor prediction = PoseFlow(frame.points, frame.pose, next_pose).to(torch::kFloat32);
    prediction.index_add_(0, built.point_index, residual);
    return prediction;
  };
  const auto count = [&](double seconds, int64_t steps) {
    model_seconds += seconds;
    ++model_calls;
    if (steps >= 0) {
      iterations += steps;
      counted_iterations = true;
    }
  };
  const auto score = [&](const EvalFrame& at,
                         const Frame& frame,
                         const torch::Tensor& next_pose,
                         const torch::Tensor& prediction) {
    bar.Advance(1);
    const bool scored = prediction.defined() && frame.flow.defined();
    if (!scored) {
      evaluator.Note(at.scene->name() + ": frames without ground-truth flow are not evaluated" +
                     (prediction.defined() && write
                          ? std::string(" (their predictions are written, not indexed)")
                          : std::string()));
    } else {
      evaluator.Add(frame, next_pose, prediction);
    }
    if (write && prediction.defined()) {
      scene_frames[static_cast<std::size_t>(at.t)].extra["prediction"] = prediction;
      if (scored)
        index.push_back({at.scene->name(), frame.key});  // index_eval.pkl: the scored frames
    }
    if (scored && !outputs.bev_dir.empty() && Contains(outputs.bev_frames, at)) {
      const torch::Tensor pose_flow =
          PoseFlow(frame.points, frame.pose, next_pose).to(torch::kFloat32);
      WriteBevPair(
          frame,
          at.t,
          pose_flow,
          prediction,
          outputs.method_label.empty() ? label : outputs.method_label,
          fs::path(outputs.bev_dir) / (at.scene->name() + "_" + std::to_string(at.t) + ".png"));
    }
  };
  // Rounds of `world` frames: rank r predicts frame begin + r; the predictions are summed into one
  // buffer (each row written by one rank, zeros elsewhere: exact), and rank 0 scores the round in
  // frame order, so the metrics are those of one process given the same predictions.
  for (std::size_t begin = 0; begin < frames.size(); begin += static_cast<std::size_t>(world)) {
    const std::size_t end = std::min(frames.size(), begin + static_cast<std::size_t>(world));
    const std::size_t mine = begin + static_cast<std::size_t>(rank);
    Frame frame;
    torch::Tensor next_pose, prediction;
    double seconds = 0.0;
    int64_t steps = -1;
    if (mine < end) {
      read(frames[mine], frame, next_pose);
      if (wanted(frame)) prediction = predict(frames[mine], frame, next_pose, seconds, steps);
    }
    if (!group) {
      if (prediction.defined()) count(seconds, steps);
      score(frames[mine], frame, next_pose, prediction);
      continue;
    }
    // Per rank of the round: rows of its prediction (-1: none, no ground truth), seconds, steps.
    torch::Tensor stats = torch::zeros({3, world}, torch::kFloat64);
    if (mine < end) {
      stats[0][rank] = prediction.defined() ? static_cast<double>(prediction.size(0)) : -1.0;
      stats[1][rank] = seconds;
      stats[2][rank] = static_cast<double>(steps);
    }
    std::vector<torch::Tensor> exchange{stats};
    group->AllReduceSum(exchange);
    std::vector<double> rows(static_cast<std::size_t>(world)), round_seconds(rows),
        round_steps(rows);
    const auto got = exchange[0].accessor<double, 2>();
    for (int r = 0; r < world; ++r) {
      rows[r] = got[0][r];
      round_seconds[r] = got[1][r];
      round_steps[r] = got[2][r];
    }
    std::vector<int64_t> offset(static_cast<std::size_t>(world) + 1, 0);
    for (int r = 0; r < world; ++r)
      offset[r + 1] = offset[r] + std::max<int64_t>(0, static_cast<int64_t>(rows[r]));
    torch::Tensor all = torch::zeros({offset.back(), 3}, torch::kFloat32);
    if (prediction.defined()) all.narrow(0, offset[rank], prediction.size(0)).copy_(prediction);
    if (offset.back() > 0) {
      std::vector<torch::Tensor> predictions{all};
      group->AllReduceSum(predictions);
      all = predictions[0];
    }
    for (std::size_t k = begin; k < end; ++k) {
      const int r = static_cast<int>(k - begin);
      if (rows[r] >= 0) count(round_seconds[r], static_cast<int64_t>(round_steps[r]));
      if (!lead) continue;
      Frame f;
      torch::Tensor f_next;
      if (k == mine) {
        f = frame;
        f_next = next_pose;
      } else {
        read(frames[k], f, f_next);
      }
      score(
          frames[k],
          f,
          f_next,
          rows[r] >= 0 ? all.narrow(0, offset[r], static_cast<int64_t>(rows[r])) : torch::Tensor());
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
      report.values.push_back({"runtime.iterations_per_frame",
                               static_cast<double>(iterations) / static_cast<double>(model_calls)});
    }
  }
  report.context.push_back({"evaluated", label});
  if (world > 1) report.context.push_back({"ranks", std::to_string(world)});
  return report;
}

EvalReport EvaluateBackbone(Backbone& backbone,
                            const std::vector<EvalFrame>& frames,
                            const WindowOptions& window,
                            const std::vector<MetricRequest>& metrics,
                            const std::string& label,
                            const EvalOutputs& outputs,
                            ProcessGroup* group) {
  backbone.eval();
  torch::NoGradGuard no_grad;
  const ResidualFlowFn forward = [&backbone](const Window& w, int64_t&) {
    Batch batch;
    batch.windows.push_back(w);
    return backbone.Forward(batch).front();
  };
  return EvaluateFlow(forward, frames, window, metrics, label, outputs, group);
}

EvalReport EvaluateBackbone(Backbone& backbone,
                            const std::vector<const Scene*>& scenes,
                            const WindowOptions& window,
                            const std::vector<MetricRequest>& metrics,
                            const std::string& label) {
  return EvaluateBackbone(backbone, EvalFrames(scenes, window.history()), window, metrics, label);
}

}  // namespace teflow
