// solver/icpflow — ICP-Flow (Lin & Caesar, CVPR 2024) as OpenSceneFlow runs it
// (src/models/icpflow.py, src/models/basic/icpflow_lib.py; defaults from conf/model/icpflow.yaml):
//
//   P0 = frame t ego-compensated into t+1 ([N, 3], window.points), P1 = frame t+1 ([M, 3]), both
//   without ground and cropped to point_cloud_range;
//   1. HDBSCAN of [P1; P0] jointly (min_cluster_size, alpha 1, min_samples = min_cluster_size);
//      the max_clusters largest clusters are kept (ties: the lower label), every other point is −1;
//   2. segment_matching.hpp: the src (P0) and dst (P1) clusters paired, registered (histogram
//      initialisation, point-to-point ICP), accepted and matched greedily;
//   3. a matched src cluster moves with its transform T: residual flow T·p − p for p ∈ P0 (the
//      reference applies T·T_ego to the raw points and subtracts the pose flow: the same thing);
//      every other point keeps the ego motion (residual 0).
// Answer: [N, 3] float32. iterations = ICP iterations summed over every registered pair.
#include <torch/torch.h>

#include <algorithm>
#include <map>

#include "point_to_point_icp.hpp"
#include "segment_matching.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/cluster/hdbscan.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace teflow::plugins {

struct IcpFlowOptions {
  TEFLOW_ARG(double, thres_dist) = 0.1;
  TEFLOW_ARG(double, translation_frame) = 1.67;
  TEFLOW_ARG(double, thres_iou) = 0.2;
  TEFLOW_ARG(int64_t, max_points) = 10000;
  TEFLOW_ARG(int64_t, min_cluster_size) = 20;
  TEFLOW_ARG(int64_t, max_clusters) = 200;
  TEFLOW_ARG(double, thres_box) = 0.1;
  TEFLOW_ARG(double, thres_rot) = 0.1;
  TEFLOW_ARG(double, thres_error) = 0.2;
  TEFLOW_ARG(int64_t, icp_iterations) = 100;
  TEFLOW_ARG(double, relative_rmse) = 1e-6;
  TEFLOW_ARG(int64_t, top_k) = 5;
  TEFLOW_ARG(int64_t, nms_kernel) = 11;
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-51.2, -51.2, -3.0, 51.2, 51.2, 3.0};
  // The size each profile gives ICP-Flow as an experiment's model, over the defaults above
  // (teflow/run/model_sizes.hpp): the range of the profile's backbones.
  static constexpr const char* kProfileSizes = R"(
smoke: {point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]}
cpu: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}
paper: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}
)";

  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, thres_dist, "histogram cell, ICP correspondence and inlier distance (m)");
    TEFLOW_FIELD(
        v, translation_frame, "largest motion of a cluster per frame (m): histogram range, checks");
    TEFLOW_FIELD(v, thres_iou, "smallest min(IoU_src, IoU_dst) of an accepted pair");
    TEFLOW_FIELD(v, max_points, "segments larger than this are randomly subsampled to it");
    TEFLOW_FIELD(
        v, min_cluster_size, "HDBSCAN's smallest cluster, and the smallest matched segment");
    TEFLOW_FIELD(v, max_clusters, "clusters kept after HDBSCAN (the largest)");
    TEFLOW_FIELD(v, thres_box, "smallest ratio of matching bounding-box sides (min/max)");
    TEFLOW_FIELD(
        v, thres_rot, "largest roll and pitch of an accepted pair, as a fraction of 90 degrees");
    TEFLOW_FIELD(v, thres_error, "largest min(mean NN error src, dst) of a kept match (m)");
    TEFLOW_FIELD(v, icp_iterations, "ICP iterations per pair at most");
    TEFLOW_FIELD(v, relative_rmse, "ICP stops when the RMSE falls by at most this fraction");
    TEFLOW_FIELD(v, top_k, "histogram peaks tried besides the zero translation");
    TEFLOW_FIELD(v, nms_kernel, "non-maximum suppression window of the histogram (cells, odd)");
    TEFLOW_FIELD(
        v, point_cloud_range, "crop of both frames [xmin, ymin, zmin, xmax, ymax, zmax] (m)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, thres_dist_ > 0, thres_dist, "thres_dist > 0");
    TEFLOW_REQUIRE(
        c, translation_frame_ > thres_dist_, translation_frame, "translation_frame > thres_dist");
    TEFLOW_REQUIRE(c, thres_iou_ >= 0 && thres_iou_ <= 1, thres_iou, "0 <= thres_iou <= 1");
    TEFLOW_REQUIRE(c, max_points_ >= 3, max_points, "max_points >= 3");
    TEFLOW_REQUIRE(c, min_cluster_size_ >= 2, min_cluster_size, "min_cluster_size >= 2");
    TEFLOW_REQUIRE(c, max_clusters_ >= 1, max_clusters, "max_clusters >= 1");
    TEFLOW_REQUIRE(c, thres_box_ >= 0 && thres_box_ <= 1, thres_box, "0 <= thres_box <= 1");
    TEFLOW_REQUIRE(c, thres_rot_ >= 0, thres_rot, "thres_rot >= 0");
    TEFLOW_REQUIRE(c, thres_error_ > 0, thres_error, "thres_error > 0");
    TEFLOW_REQUIRE(c, icp_iterations_ >= 1, icp_iterations, "icp_iterations >= 1");
    TEFLOW_REQUIRE(c, relative_rmse_ >= 0, relative_rmse, "relative_rmse >= 0");
    TEFLOW_REQUIRE(c, top_k_ >= 1, top_k, "top_k >= 1");
    TEFLOW_REQUIRE(c, nms_kernel_ >= 1 && nms_kernel_ % 2 == 1, nms_kernel, "an odd number >= 1");
    c.Require(point_cloud_range_.size() == 6,
              "point_cloud_range",
              point_cloud_range_.size(),
              "six numbers");
  }
};

// HDBSCAN labels with only the `keep` largest clusters (ties: the lower label); the rest −1.
torch::Tensor KeepLargestClusters(const torch::Tensor& labels, int64_t keep) {
  std::map<int64_t, int64_t> sizes;
  const auto l = labels.accessor<int64_t, 1>();
  for (int64_t i = 0; i < labels.size(0); ++i)
    if (l[i] >= 0) ++sizes[l[i]];
  std::vector<std::pair<int64_t, int64_t>> by_size(sizes.begin(), sizes.end());
  std::stable_sort(by_size.begin(), by_size.end(), [](const auto& a, const auto& b) {
    return a.second > b.second;
  });
  std::vector<char> kept(by_size.empty() ? 0 : static_cast<std::size_t>(sizes.rbegin()->first + 1),
                         0);
  for (std::size_t k = 0; k < by_size.size() && static_cast<int64_t>(k) < keep; ++k)
    kept[static_cast<std::size_t>(by_size[k].first)] = 1;
  torch::Tensor out = labels.clone();
  auto o = out.accessor<int64_t, 1>();
  for (int64_t i = 0; i < out.size(0); ++i)
    if (o[i] >= 0 && !kept[static_cast<std::size_t>(o[i])]) o[i] = -1;
  return out;
}

class IcpFlow final : public Solver {
 public:
  using Options = IcpFlowOptions;
  explicit IcpFlow(const Options& options) : options_(options) {}

  SolverNeeds Needs() const override { return SolverNeeds::Cropped(options_.point_cloud_range()); }

  SolverResult Solve(const Window& window, const SolverContext& context) override {
    torch::Tensor p0, p1;
    SolverResult result;
    if (!SolverPairInputs(window, "solver/icpflow", p0, p1, result))
      return result;  // the pose flow alone

    const Options& o = options_;
    HdbscanOptions clustering;
    clustering.min_cluster_size(o.min_cluster_size()).alpha(1.0).threads(context.threads);
    const torch::Tensor labels =
        KeepLargestClusters(Hdbscan(torch::cat({p1, p0}), clustering).labels, o.max_clusters());
    const torch::Tensor dst_labels = labels.slice(0, 0, p1.size(0)).contiguous();
    const torch::Tensor src_labels = labels.slice(0, p1.size(0)).contiguous();

    icpflow::MatchingParams params;
    params.thres_dist = o.thres_dist(), params.translation_frame = o.translation_frame();
    params.thres_iou = o.thres_iou(), params.max_points = o.max_points();
    params.min_cluster_size = o.min_cluster_size(), params.thres_box = o.thres_box();
    params.thres_rot = o.thres_rot(), params.thres_error = o.thres_error();
    params.icp_iterations = o.icp_iterations(), params.relative_rmse = o.relative_rmse();
    params.top_k = o.top_k(), params.nms_kernel = o.nms_kernel();
    const icpflow::MatchingOutcome outcome =
        icpflow::MatchSegments(p0, p1, src_labels, dst_labels, params, context.threads);

    for (const icpflow::SegmentMatch& m : outcome.matches) {
      const torch::Tensor rows = src_labels.eq(m.src_label).nonzero().select(1, 0);
      const torch::Tensor points = p0.index_select(0, rows);
      result.flow.index_copy_(0, rows, icpflow::Transformed(points, m.transform) - points);
    }
    result.iterations = outcome.icp_iterations;
    TEFLOW_LOG(kDebug) << "solver/icpflow: " << window.scene << " frame " << window.frame_index
                       << ": " << outcome.pairs_registered << " pairs registered, "
                       << outcome.matches.size() << " matched";
    return result;
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::IcpFlow,
              teflow::Solver,
              "icpflow",
              "ICP-Flow: joint HDBSCAN clusters of both frames, histogram-initialised "
              "point-to-point ICP per pair, "
              "greedy matching (test-time registration, no training)");
