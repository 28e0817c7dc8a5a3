// segmenter/ground_truth — oracle labels from the ground truth, in the label fields DUFOMap +
// HDBSCAN produce, so any experiment can run with `labels.chain: [{name: ground_truth}]` and
// measure what perfect labels are worth (the "labels" rung of experiments/diagnose.yaml). An
// oracle plugin (TEFLOW_ORACLE_PLUGIN): it is given the scenes' ground truth, and every report row
// whose supervisor trains on its labels is marked.
//
// Per frame i with N points (positions p, [N, 3] float32, sensor frame):
//   residual r = flow − (E·p − p), E = pose_{i+1}⁻¹·pose_i (the evaluation's pose flow; the stored
//                `ego_motion` when frame i+1 is not in the scene);
//   "dufo"        [N] uint8  = 1 where ‖r‖ ≥ dynamic_threshold (0.05 m/frame, the evaluation's
//                 dynamic rule), flow_is_valid, finite, and not ground; 0 elsewhere;
//   "dufocluster" [N] int16  = flow_instance_id where dufo = 1 and the instance has at least
//                 min_cluster_points dynamic points in the frame; 0 elsewhere (instance 0 = no
//                 object).
// The last frame of a scene has no flow (OpenSceneFlow's layout): its points are dynamic where
// their instance was dynamic in the frame before (`last_frame: previous`), or all static
// (`static`).
#include <torch/torch.h>

#include <set>
#include <string>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow::plugins {

/// Labels of a frame without flow: the instance's label in the frame before, or static.
enum class LastFrameLabels { kPrevious, kStatic };
TEFLOW_ENUM_NAMES(LastFrameLabels,
                  {LastFrameLabels::kPrevious, "previous"},
                  {LastFrameLabels::kStatic, "static"})

struct GroundTruthSegmenterOptions {
  TEFLOW_ARG(double, dynamic_threshold) = 0.05;
  TEFLOW_ARG(int64_t, min_cluster_points) = 1;
  TEFLOW_ARG(LastFrameLabels, last_frame) = LastFrameLabels::kPrevious;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v,
                 dynamic_threshold,
                 "m/frame: a point is dynamic when its residual flow is at least this");
    TEFLOW_FIELD(
        v, min_cluster_points, "an instance with fewer dynamic points in a frame gets no cluster");
    TEFLOW_ENUM(
        v,
        last_frame,
        "frames without flow: dynamic where the instance was dynamic in the frame before, or "
        "all static");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, dynamic_threshold_ >= 0, dynamic_threshold, "dynamic_threshold >= 0");
    TEFLOW_REQUIRE(c, min_cluster_points_ >= 1, min_cluster_points, "min_cluster_points >= 1");
  }
};

class GroundTruthSegmenter final : public Segmenter {
 public:
  using Options = GroundTruthSegmenterOptions;
  explicit GroundTruthSegmenter(const Options& options) : options_(options) {}

  std::vector<std::string> Consumes() const override { return {}; }
  std::vector<std::string> Produces() const override { return {"dufo", "dufocluster"}; }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    std::set<int64_t> previous_dynamic;  // instances dynamic in the frame before
    for (int64_t i = 0; i < scene.size(); ++i) {
      const Frame f = scene.Read(i);
      const int64_t n = f.size();
      torch::Tensor instance = f.instance_id.defined() ? f.instance_id.to(torch::kInt64)
                                                       : torch::zeros({n}, torch::kInt64);
      torch::Tensor dynamic;
      if (f.flow.defined()) {
        if (f.flow.dim() != 2 || f.flow.size(0) != n || f.flow.size(1) != 3) {
          throw DataError("segmenter/ground_truth: scene " + scene.name() + ", frame " +
                          std::to_string(i) + ": flow is " + c10::str(f.flow.sizes()) +
                          ", expected [" + std::to_string(n) + ", 3]");
        }
        // The pose flow as the evaluation takes it (from the poses); the stored ego_motion only
        // when the next frame is not in the scene.
        torch::Tensor ego =
            i + 1 < scene.size() ? RelativePose(f.pose, scene.Read(i + 1).pose) : f.ego_motion;
        if (!ego.defined()) {
          throw DataError(
              "segmenter/ground_truth: scene " + scene.name() + ", frame " + std::to_string(i) +
              " has flow but neither an ego_motion nor a next frame to take its pose flow from");
        }
        const torch::Tensor residual =
            f.flow.to(torch::kFloat32) - (TransformPoints(f.points, ego) - f.points);
        dynamic = torch::isfinite(residual).all(1) &
                  (residual.norm(2, 1) >= options_.dynamic_threshold());
        if (f.flow_is_valid.defined()) dynamic &= f.flow_is_valid.to(torch::kBool);
      } else if (options_.last_frame() == LastFrameLabels::kPrevious && !previous_dynamic.empty()) {
        dynamic = torch::zeros({n}, torch::kBool);
        for (int64_t id : previous_dynamic) dynamic |= instance == id;
      } else {
        dynamic = torch::zeros({n}, torch::kBool);
      }
      if (f.ground_mask.defined()) dynamic &= f.ground_mask.to(torch::kBool).logical_not();
      torch::Tensor cluster = torch::where(dynamic, instance, torch::zeros_like(instance));
      previous_dynamic.clear();
      if (dynamic.any().item<bool>()) {
        const auto [ids, inverse, counts] =
            at::_unique2(cluster.index({dynamic}), true, false, true);
        for (int64_t k = 0; k < ids.size(0); ++k) {
          const int64_t id = ids[k].item<int64_t>();
          if (id == 0) continue;
          previous_dynamic.insert(id);
          if (counts[k].item<int64_t>() < options_.min_cluster_points())
            cluster.masked_fill_(cluster == id, 0);
        }
      }
      auto& out = labels.frames.at(static_cast<std::size_t>(i));
      out["dufo"] = dynamic.to(torch::kUInt8);
      out["dufocluster"] = cluster.to(torch::kInt16);
      if (context.progress) context.progress(i + 1, scene.size());
    }
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_ORACLE_PLUGIN(teflow::plugins::GroundTruthSegmenter,
                     teflow::Segmenter,
                     "ground_truth",
                     "Oracle labels from the ground truth (dynamic = residual flow >= 0.05 "
                     "m/frame, clusters = instances)");
