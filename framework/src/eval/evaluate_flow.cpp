// EvaluateFlow (teflow/eval/evaluate_backbone.hpp): the evaluation loop every model shares —
// read a frame, build its window, call the model, score, draw and write — alone or over the
// ranks of a process group (rounds of `world` frames, see eval_round.hpp).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "eval_round.hpp"
#include "prediction_writer.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow {
namespace {

// What a stopped evaluation says (nothing of it is kept: eval.json is written at its end).
constexpr const char* kEvalStopHow =
    "nothing of this evaluation is kept; continue with --resume (it evaluates again)";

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

// One evaluated frame as read: the frame and the pose of t+1 (undefined when the model does not
// run on it).
struct ReadFrame {
  Frame frame;
  torch::Tensor next_pose;
};

// The model's wall time and iterations over its calls; appended to the report as runtime.*.
struct ModelTimes {
  double seconds = 0.0;
  int64_t calls = 0, iterations = 0;
  bool counted_iterations = false;

  void Add(double call_seconds, int64_t call_iterations) {
    seconds += call_seconds;
    ++calls;
    if (call_iterations >= 0) {
      iterations += call_iterations;
      counted_iterations = true;
    }
  }

  void AppendTo(EvalReport& report) const {
    if (calls == 0) return;
    const double per_frame = seconds / static_cast<double>(calls);
    report.values.push_back({"runtime.seconds_per_frame", per_frame});
    report.values.push_back({"runtime.seconds_per_157_frames", 157.0 * per_frame});
    if (counted_iterations) {
      report.values.push_back({"runtime.iterations_per_frame",
                               static_cast<double>(iterations) / static_cast<double>(calls)});
    }
  }
};

// The state of one evaluation: the metrics, the progress bar, the written predictions and the
// model's timing. Only the lead rank scores, draws and writes.
class FlowEvaluation {
 public:
  FlowEvaluation(const ResidualFlowFn& model,
                 const WindowOptions& window,
                 const std::vector<MetricRequest>& metrics,
                 const std::string& label,
                 const EvalOutputs& outputs,
                 std::size_t frame_count,
                 bool lead)
      : model_(model),
        window_(window),
        label_(label),
        outputs_(outputs),
        evaluator_(metrics),
        bar_("eval " + label, static_cast<long>(frame_count), BarOptions(lead)),
        writer_(lead ? outputs.predictions_dir : std::string()) {}

  // Frame t and the pose of t+1 (read only when the model runs on the frame: those with ground
  // truth, and the others on request).
  ReadFrame Read(const EvalFrame& at) {
    ReadFrame r;
    r.frame = writer_.FrameAt(*at.scene, at.t);
    if (Wanted(r.frame)) r.next_pose = writer_.FrameAt(*at.scene, at.t + 1).pose;
    return r;
  }

  // This rank's part of a round: its frame read and, where wanted, predicted.
  RoundEntry Predict(const EvalFrame& at, const ReadFrame& read) {
    RoundEntry entry;
    entry.has_frame = true;
    if (Wanted(read.frame))
      entry.prediction = Prediction(at, read, entry.seconds, entry.iterations);
    return entry;
  }

  void Count(double seconds, int64_t iterations) { times_.Add(seconds, iterations); }

  void Score(const EvalFrame& at, const ReadFrame& read, const torch::Tensor& prediction) {
    bar_.Advance(1);
    const Frame& frame = read.frame;
    const bool scored = prediction.defined() && frame.flow.defined();
    if (!scored) {
      evaluator_.Note(at.scene->name() + ": frames without ground-truth flow are not evaluated" +
                      (prediction.defined() && writer_.enabled()
                           ? std::string(" (their predictions are written, not indexed)")
                           : std::string()));
    } else {
      evaluator_.Add(frame, read.next_pose, prediction);
    }
    writer_.Record(*at.scene, at.t, prediction, scored);
    if (scored && !outputs_.bev_dir.empty() && Contains(outputs_.bev_frames, at)) {
      const torch::Tensor pose_flow =
          PoseFlow(frame.points, frame.pose, read.next_pose).to(torch::kFloat32);
      WriteBevPair(
          frame,
          at.t,
          pose_flow,
          prediction,
          outputs_.method_label.empty() ? label_ : outputs_.method_label,
          fs::path(outputs_.bev_dir) / (at.scene->name() + "_" + std::to_string(at.t) + ".png"));
    }
  }

  EvalReport Finish(int world) {
    writer_.Finish();
    bar_.Finish();
    EvalReport report = evaluator_.Report();
    times_.AppendTo(report);
    report.context.push_back({"evaluated", label_});
    if (world > 1) report.context.push_back({"ranks", std::to_string(world)});
    return report;
  }

 private:
  static ProgressBar::Options BarOptions(bool lead) {
    ProgressBar::Options options;
    if (!lead) options.stream = nullptr;
    return options;
  }

  bool Wanted(const Frame& frame) const {
    return frame.flow.defined() || outputs_.predict_unscored;
  }

  // The model's absolute flow for every point of the frame [N, 3] float32 (the pose flow where it
  // predicts nothing); `seconds` and `iterations` of the call.
  torch::Tensor Prediction(const EvalFrame& at,
                           const ReadFrame& read,
                           double& seconds,
                           int64_t& iterations) {
    const Window built = BuildWindow(*at.scene, at.t, window_);
    const auto started = std::chrono::steady_clock::now();
    const torch::Tensor residual = model_(built, iterations).to(torch::kCPU, torch::kFloat32);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (residual.dim() != 2 || residual.size(1) != 3 || residual.size(0) != built.points.size(0)) {
      throw ShapeError("eval " + label_ + ": " + at.scene->name() + " frame " +
                       std::to_string(at.t) + ": the model returned " + c10::str(residual.sizes()) +
                       " for " + std::to_string(built.points.size(0)) + " points; expected [N, 3]");
    }
    torch::Tensor prediction =
        PoseFlow(read.frame.points, read.frame.pose, read.next_pose).to(torch::kFloat32);
    prediction.index_add_(0, built.point_index, residual);
    return prediction;
  }

  const ResidualFlowFn& model_;
  const WindowOptions& window_;
  const std::string label_;
  const EvalOutputs& outputs_;
  Evaluator evaluator_;
  ProgressBar bar_;
  PredictionWriter writer_;
  ModelTimes times_;
};

}  // namespace

EvalReport EvaluateFlow(const ResidualFlowFn& model, const EvalRequest& request) {
  const std::vector<EvalFrame>& frames = request.frames;
  const std::string& label = request.label;
  ProcessGroup* const group = request.group;
  const int world = group ? group->world_size() : 1, rank = group ? group->rank() : 0;
  FlowEvaluation run(
      model, request.window, request.metrics, label, request.outputs, frames.size(), rank == 0);
  if (!group) {
    for (const EvalFrame& at : frames) {
      ThrowIfStopRequested("eval " + label, kEvalStopHow);
      const ReadFrame read = run.Read(at);
      const RoundEntry entry = run.Predict(at, read);
      if (entry.prediction.defined()) run.Count(entry.seconds, entry.iterations);
      run.Score(at, read, entry.prediction);
    }
    return run.Finish(world);
  }
  // Rounds of `world` frames: rank r predicts frame begin + r, and rank 0 scores the round in
  // frame order.
  for (std::size_t begin = 0; begin < frames.size(); begin += static_cast<std::size_t>(world)) {
    const std::size_t end = std::min(frames.size(), begin + static_cast<std::size_t>(world));
    const std::size_t mine = begin + static_cast<std::size_t>(rank);
    ThrowIfStopRequested("eval " + label, kEvalStopHow);
    ReadFrame read;
    RoundEntry entry;
    if (mine < end) {
      read = run.Read(frames[mine]);
      entry = run.Predict(frames[mine], read);
    }
    const RoundShare share = ShareRound(*group, entry);
    for (std::size_t k = begin; k < end; ++k) {
      const int r = static_cast<int>(k - begin);
      if (share.Predicted(r)) run.Count(share.seconds[r], share.iterations[r]);
      if (rank != 0) continue;
      run.Score(frames[k], k == mine ? read : run.Read(frames[k]), share.PredictionOf(r));
    }
  }
  return run.Finish(world);
}

}  // namespace teflow
