// teflow/eval/evaluator.hpp — feeds per-frame predictions and ground truth to metric plugins and
// returns their values and tables (reference/data-and-evaluation.md §3.1).
//
// One evaluated frame t, the OpenSceneFlow way (eval.py → eval_only_step_):
//   pose_flow = p·Rᵀ + t − p with [R | t] = pose_{t+1}⁻¹ · pose_t (float64, then float32), on the
//               stored points (cal_pose0to1);
//   m         = eval_mask & ~ground_mask (no eval_mask: ~ground; no ground mask either: all
//   points); every metric receives prediction[m], flow[m], pose_flow[m], points[m],
//   flow_is_valid[m] and flow_category_indices[m]. Predictions are ABSOLUTE flow [N, 3] float32 for
//   all N points.
// A frame without flow_is_valid counts every point valid; without flow_category_indices every
// point is background (0) and the report says so in `notes`.
#pragma once

#include <torch/types.h>

#include <memory>
#include <string>
#include <vector>

#include "teflow/api/metric.hpp"
#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/data/frame.hpp"

namespace teflow {

/// A metric plugin by name ("threeway_epe") with its YAML options (an empty map = defaults).
struct TEFLOW_API MetricRequest {
  std::string name;
  ConfigNode options = ConfigNode::Map();
};

/// Builds the MetricFrame of frame `frame` (with ground truth) whose next frame has pose
/// `next_pose`, for `prediction` ([N, 3] absolute flow of all points). Throws DataError naming the
/// scene, frame and tensor when ground truth is missing or shapes disagree. `notes` collects
/// one-line remarks (e.g. "no flow_category_indices: all points background").
TEFLOW_API MetricFrame MakeMetricFrame(const Frame& frame,
                                       const torch::Tensor& next_pose,
                                       const torch::Tensor& prediction,
                                       std::vector<std::string>* notes = nullptr);

/// Everything an evaluation produced: values by stable dotted name, in metric order, and the
/// metrics' own tables.
struct TEFLOW_API EvalReport {
  struct Table {
    std::string metric;  ///< plugin name
    std::string text;
  };
  std::vector<MetricValue> values;
  std::vector<Table> tables;
  int64_t frames = 0;
  std::vector<std::string> notes;  ///< data remarks and skipped frames, each once
  /// Context written into the JSON header: data folder, prediction key, index file, ...
  std::vector<std::pair<std::string, std::string>> context;

  /// NaN when the key is absent.
  double Value(const std::string& key) const;
  /// The metrics' tables one after another, then the notes.
  std::string ToText() const;
  /// "key,value" lines with a header; NaN written as "nan".
  std::string ToCsv() const;
  /// {"teflow_version": ..., "context": {...}, "frames": n, "metrics": {"a.b": v, ...}, "notes":
  /// [...]} with values at full double precision and NaN written as null (JSON has no NaN).
  std::string ToJson() const;
};

class TEFLOW_API Evaluator {
 public:
  /// Creates every metric through Registry::Global() (plugins must be loaded). Throws
  /// PluginNotFoundError listing the available metrics, or ConfigError for bad options.
  explicit Evaluator(const std::vector<MetricRequest>& metrics);
  /// Takes ready metric objects (tests, in-process use); `names` label their tables.
  Evaluator(std::vector<std::shared_ptr<Metric>> metrics, std::vector<std::string> names);
  ~Evaluator();

  void Add(const MetricFrame& frame);
  /// Convenience: MakeMetricFrame + Add; its notes go into the report.
  void Add(const Frame& frame, const torch::Tensor& next_pose, const torch::Tensor& prediction);
  void Note(const std::string& note);
  EvalReport Report() const;
  int64_t frames() const { return frames_; }

 private:
  std::vector<std::shared_ptr<Metric>> metrics_;
  std::vector<std::string> names_;
  std::vector<std::string> notes_;
  int64_t frames_ = 0;
};

}  // namespace teflow
