#include "teflow/eval/evaluator.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "teflow/core/error.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {
namespace {

std::string FrameName(const Frame& f) { return "scene " + f.scene + ", frame " + f.key; }

void CheckPerPoint(const Frame& f, const torch::Tensor& t, const char* what, int64_t columns) {
  const int64_t n = f.size();
  const bool ok = columns == 0 ? (t.dim() == 1 && t.size(0) == n)
                               : (t.dim() == 2 && t.size(0) == n && t.size(1) == columns);
  if (!ok) {
    throw DataError(FrameName(f) + ": " + what + " has shape " + c10::str(t.sizes()) +
                    ", expected [" + std::to_string(n) +
                    (columns ? ", " + std::to_string(columns) : std::string()) + "] (" +
                    std::to_string(n) + " points)");
  }
}

void AddNote(std::vector<std::string>& notes, const std::string& note) {
  if (std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
}

}  // namespace

MetricFrame MakeMetricFrame(const Frame& frame,
                            const torch::Tensor& next_pose,
                            const torch::Tensor& prediction,
                            std::vector<std::string>* notes) {
  if (!frame.flow.defined()) {
    throw DataError(FrameName(frame) +
                    " has no ground-truth flow (h5 key 'flow'); only frames with ground truth "
                    "can be evaluated");
  }
  if (!prediction.defined()) throw DataError(FrameName(frame) + ": no prediction given");
  CheckPerPoint(frame, frame.flow, "flow", 3);
  CheckPerPoint(frame, prediction, "the prediction", 3);
  CheckRigid(frame.pose, FrameName(frame) + " pose");
  CheckRigid(next_pose, FrameName(frame) + " next frame's pose");
  const int64_t n = frame.size();
  torch::Tensor keep = torch::ones({n}, torch::kBool);
  if (frame.eval_mask.defined()) {
    const torch::Tensor m = frame.eval_mask.reshape({-1}).to(torch::kBool);
    CheckPerPoint(frame, m, "eval_mask", 0);
    keep = m.clone();
  }
  if (frame.ground_mask.defined()) {
    CheckPerPoint(frame, frame.ground_mask, "ground_mask", 0);
    keep &= ~frame.ground_mask.to(torch::kBool);
  }
  const torch::Tensor pose_flow = PoseFlow(frame.points, frame.pose, next_pose);
  MetricFrame out;
  out.scene = frame.scene;
  out.key = frame.key;
  out.points = frame.points.index({keep}).to(torch::kFloat32);
  out.prediction = prediction.index({keep}).to(torch::kFloat32);
  out.gt_flow = frame.flow.index({keep}).to(torch::kFloat32);
  out.pose_flow = pose_flow.index({keep});
  if (frame.flow_is_valid.defined()) {
    CheckPerPoint(frame, frame.flow_is_valid, "flow_is_valid", 0);
    out.valid = frame.flow_is_valid.index({keep}).to(torch::kBool);
  } else {
    out.valid = torch::ones({out.points.size(0)}, torch::kBool);
    if (notes) AddNote(*notes, "no flow_is_valid in the data: every point counted valid");
  }
  if (frame.flow_category.defined()) {
    CheckPerPoint(frame, frame.flow_category, "flow_category_indices", 0);
    out.category = frame.flow_category.index({keep}).to(torch::kUInt8);
  } else {
    out.category = torch::zeros({out.points.size(0)}, torch::kUInt8);
    if (notes)
      AddNote(*notes, "no flow_category_indices in the data: every point counted as background");
  }
  return out;
}

Evaluator::Evaluator(const std::vector<MetricRequest>& metrics) {
  if (metrics.empty()) throw ConfigError("evaluation needs at least one metric");
  for (const MetricRequest& r : metrics) {
    metrics_.push_back(
        Registry::Global().Create<Metric>(r.name, r.options, "metric '" + r.name + "'"));
    names_.push_back(r.name);
  }
  for (auto& m : metrics_) m->Reset();
}

Evaluator::Evaluator(std::vector<std::shared_ptr<Metric>> metrics, std::vector<std::string> names)
    : metrics_(std::move(metrics)), names_(std::move(names)) {
  if (metrics_.size() != names_.size()) throw ConfigError("Evaluator: one name per metric");
  for (auto& m : metrics_) m->Reset();
}

Evaluator::~Evaluator() = default;

void Evaluator::Add(const MetricFrame& frame) {
  for (auto& m : metrics_) m->Add(frame);
  ++frames_;
}

void Evaluator::Add(const Frame& frame,
                    const torch::Tensor& next_pose,
                    const torch::Tensor& prediction) {
  Add(MakeMetricFrame(frame, next_pose, prediction, &notes_));
}

void Evaluator::Note(const std::string& note) { AddNote(notes_, note); }

EvalReport Evaluator::Report() const {
  EvalReport r;
  r.frames = frames_;
  r.notes = notes_;
  for (std::size_t i = 0; i < metrics_.size(); ++i) {
    for (MetricValue& v : metrics_[i]->Values()) r.values.push_back(std::move(v));
    r.tables.push_back({names_[i], metrics_[i]->Table()});
  }
  return r;
}

double EvalReport::Value(const std::string& key) const {
  for (const MetricValue& v : values)
    if (v.key == key) return v.value;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace teflow
