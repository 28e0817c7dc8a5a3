// segmenter/seflowpp_auto — SeFlow++'s self-supervised labels, OpenSceneFlow's `seflowpp_auto`
// (src/autolabel.py) with the `nnd` field its process.py writes (reference/data-and-evaluation.md
// §2.1–2.2, labels-dufomap-hdbscan.md §5):
//   "nnd"  [N] uint8: 1 when the point, moved into frame t+1 by the ego motion (the last frame of a
//          scene: into t−1), has its nearest frame-(t±1) point at a distance d with
//          nnd_min ≤ d < nnd_max (0.14 m and 4.4 m): it has no counterpart where a static point
//          would be, but one close enough to be its own motion;
//   "seflowpp_auto" [N] int16: for every cluster k ≥ 1 of "cluster" (HDBSCAN of all non-ground
//          points, segmenter/hdbscan with input: non_ground), with r_dufo and r_nnd the fractions
//          of its points marked by "dufo" and by "nnd": k on its points when
//          min(r_dufo, r_nnd) > tau1 and max(r_dufo, r_nnd) > tau2 (0.05 and 0.30), 0 elsewhere.
// When a frame has "seflowpp_auto", the windows take their dynamic mask (label > 0) and clusters
// (the label) from it instead of dufo / dufocluster (teflow/data/labelled_scene.hpp), as
// OpenSceneFlow's `ssl_label=seflowpp_auto` does; supervisor/seflowpp is trained on them in
// experiments/compare_baselines.yaml.
#include <torch/torch.h>

#include <algorithm>
#include <string>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow::plugins {

struct SeflowppAutoOptions {
  TEFLOW_ARG(double, tau1) = 0.05;
  TEFLOW_ARG(double, tau2) = 0.30;
  TEFLOW_ARG(double, nnd_min) = 0.14;
  TEFLOW_ARG(double, nnd_max) = 4.4;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v,
        tau1,
        "a cluster is dynamic when the smaller of its dufo and nnd fractions exceeds this ...");
    TEFLOW_FIELD(
        v,
        tau2,
        "... and the larger exceeds this (the reference suggests 0.01 / 0.05 for highways)");
    TEFLOW_FIELD(
        v,
        nnd_min,
        "metres: a point is nnd-marked from this nearest-neighbour distance to frame t+1 ...");
    TEFLOW_FIELD(v, nnd_max, "... up to (excluding) this one");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, tau1_ >= 0 && tau1_ < 1, tau1, "0 <= tau1 < 1");
    TEFLOW_REQUIRE(c, tau2_ >= 0 && tau2_ < 1, tau2, "0 <= tau2 < 1");
    TEFLOW_REQUIRE(c, nnd_min_ >= 0, nnd_min, "nnd_min >= 0");
    TEFLOW_REQUIRE(c, nnd_max_ > nnd_min_, nnd_max, "nnd_max > nnd_min");
  }
};

class SeflowppAuto final : public Segmenter {
 public:
  using Options = SeflowppAutoOptions;
  explicit SeflowppAuto(const Options& options) : options_(options) {}

  std::vector<std::string> Consumes() const override { return {"dufo", "cluster"}; }
  std::vector<std::string> Produces() const override { return {"nnd", "seflowpp_auto"}; }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    if (scene.size() < 2) {
      throw DataError("segmenter/seflowpp_auto: scene " + scene.name() + " has " +
                      std::to_string(scene.size()) + " frame(s); nnd needs a frame t+1 (or t−1)");
    }
    Frame next = scene.Read(1), current = scene.Read(0), previous;
    for (int64_t i = 0; i < scene.size(); ++i) {
      if (i > 0) {
        previous = std::move(current);
        current = std::move(next);
        if (i + 1 < scene.size()) next = scene.Read(i + 1);
      }
      const Frame& other = i + 1 < scene.size() ? next : previous;  // the last frame looks back
      auto& frame_labels = labels.frames[static_cast<std::size_t>(i)];
      const torch::Tensor nnd = NearestNeighbourMark(current, other, context.threads);
      const torch::Tensor dufo = labels.At(i, "dufo").reshape({-1}).to(torch::kBool);
      const torch::Tensor cluster = labels.At(i, "cluster").reshape({-1}).to(torch::kInt64);
      if (dufo.size(0) != current.size() || cluster.size(0) != current.size()) {
        throw DataError("segmenter/seflowpp_auto: scene " + scene.name() + ", frame " +
                        current.key + ": dufo has " + std::to_string(dufo.size(0)) +
                        " and cluster " + std::to_string(cluster.size(0)) + " entries for " +
                        std::to_string(current.size()) + " points");
      }
      frame_labels["nnd"] = nnd.to(torch::kUInt8);
      frame_labels["seflowpp_auto"] = DynamicClusters(cluster, dufo, nnd).to(torch::kInt16);
      if (context.progress) context.progress(i + 1, scene.size());
    }
  }

 private:
  // [N] bool: the ego-compensated nearest-neighbour distance of each point of `frame` to `other`
  // in [nnd_min, nnd_max).
  torch::Tensor NearestNeighbourMark(const Frame& frame, const Frame& other, int threads) const {
    if (frame.size() == 0) return torch::zeros({0}, torch::kBool);
    if (other.size() == 0) return torch::zeros({frame.size()}, torch::kBool);
    const torch::Tensor moved = TransformPoints(frame.points, RelativePose(frame.pose, other.pose));
    const torch::Tensor d =
        NearestNeighbors(moved, other.points, 1, threads).dist2.reshape({-1}).sqrt();
    return (d >= options_.nnd_min()) & (d < options_.nnd_max());
  }

  // [N] int64: the cluster id on the points of clusters that pass the two-threshold rule, 0
  // elsewhere.
  torch::Tensor DynamicClusters(const torch::Tensor& cluster,
                                const torch::Tensor& dufo,
                                const torch::Tensor& nnd) const {
    torch::Tensor out = torch::zeros_like(cluster);
    const int64_t ids = cluster.numel() ? cluster.max().item<int64_t>() + 1 : 0;
    if (ids <= 1) return out;
    const torch::Tensor in_cluster = cluster > 0;
    const torch::Tensor id = cluster.masked_select(in_cluster);
    const auto count = torch::bincount(id, {}, ids).to(torch::kFloat64);
    const auto r_dufo =
        torch::bincount(id, dufo.masked_select(in_cluster).to(torch::kFloat64), ids) /
        count.clamp_min(1);
    const auto r_nnd = torch::bincount(id, nnd.masked_select(in_cluster).to(torch::kFloat64), ids) /
                       count.clamp_min(1);
    const torch::Tensor dynamic = (torch::minimum(r_dufo, r_nnd) > options_.tau1()) &
                                  (torch::maximum(r_dufo, r_nnd) > options_.tau2()) & (count > 0);
    dynamic[0] = false;  // 0 is ground or noise, never a cluster
    return torch::where(dynamic.index_select(0, cluster), cluster, out);
  }

  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::SeflowppAuto,
    teflow::Segmenter,
    "seflowpp_auto",
    "SeFlow++ labels: nnd (ego-compensated NN distance to t+1 in [0.14, 4.4) m) and seflowpp_auto "
    "(non-ground clusters with enough dufo and nnd points)");
