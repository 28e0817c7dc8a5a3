// segmenter/icp_poses — refines a scene's poses before DUFOMap, which trusts them: frame-to-frame
// point-to-plane ICP (point_to_plane_icp.hpp) seeded by the given relative poses,
//   T_i = ICP(frame i → frame i−1, seed pose_{i−1}⁻¹ · pose_i),   pose'_0 = pose_0,
//   pose'_i = pose'_{i−1} · T_i,
// on both scans restricted to min_range < ‖p‖ < max_range and reduced to voxel centroids.
// Produces "pose_refined" ([4, 4] float64 per frame, sensor -> world like Frame::pose), which
// segmenter/dufomap uses instead of the stored pose when an earlier link produced it; the label
// stage writes it into the sidecar and a KITTI-style <scene>.poses.txt beside it.
#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "point_to_plane_icp.hpp"
#include "teflow/api/segmenter.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/parallel.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/geometry/voxel.hpp"

namespace teflow::plugins {

struct IcpPosesOptions {
  TEFLOW_ARG(double, voxel) = 0.3;
  TEFLOW_ARG(double, min_range) = 2.0;
  TEFLOW_ARG(double, max_range) = 40.0;
  TEFLOW_ARG(double, max_distance) = 1.0;
  TEFLOW_ARG(double, huber) = 0.1;
  TEFLOW_ARG(int64_t, iterations) = 20;
  TEFLOW_ARG(int64_t, normal_neighbours) = 10;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, voxel, "scans are reduced to one centroid per voxel of this size (m)");
    TEFLOW_FIELD(v, min_range, "use points farther than this from the sensor (m)");
    TEFLOW_FIELD(v, max_range, "use points nearer than this (m)");
    TEFLOW_FIELD(v, max_distance, "correspondences farther apart than this are ignored (m)");
    TEFLOW_FIELD(v, huber, "Huber loss scale of the point-to-plane residual (m)");
    TEFLOW_FIELD(v, iterations, "correspondence/solve rounds per frame pair");
    TEFLOW_FIELD(v, normal_neighbours, "neighbours of the target normal estimate");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, voxel_ > 0, voxel, "voxel > 0");
    TEFLOW_REQUIRE(c, max_range_ > min_range_, max_range, "max_range > min_range");
    TEFLOW_REQUIRE(c, max_distance_ > 0, max_distance, "max_distance > 0");
    TEFLOW_REQUIRE(c, huber_ > 0, huber, "huber > 0");
    TEFLOW_REQUIRE(c, iterations_ >= 1, iterations, "iterations >= 1");
    TEFLOW_REQUIRE(
        c, normal_neighbours_ >= 3 && normal_neighbours_ <= 64, normal_neighbours, "3..64");
  }
};

class IcpPoses final : public Segmenter {
 public:
  using Options = IcpPosesOptions;
  explicit IcpPoses(const Options& options) : options_(options) {}

  std::vector<std::string> Consumes() const override { return {}; }
  std::vector<std::string> Produces() const override { return {"pose_refined"}; }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    icp::IcpParams params;
    params.max_distance = options_.max_distance();
    params.huber = options_.huber();
    params.iterations = static_cast<int>(options_.iterations());
    params.normal_neighbours = static_cast<int>(options_.normal_neighbours());
    params.threads = WorkerCount(context.threads);
    torch::Tensor previous_cloud, previous_given, previous_refined;
    double correction_m = 0, correction_deg = 0, rms = 0;
    for (int64_t i = 0; i < scene.size(); ++i) {
      const Frame f = scene.Read(i);
      CheckRigid(f.pose, "scene " + scene.name() + ", frame " + f.key + " pose");
      const torch::Tensor cloud = Reduce(f.points);
      torch::Tensor refined = f.pose.clone();
      if (i > 0) {
        const Eigen::Isometry3d seed =
            ToIsometry(RelativePose(f.pose, previous_given));  // frame i -> frame i-1
        const icp::IcpResult r = icp::PointToPlaneIcp(cloud, previous_cloud, seed, params);
        const Eigen::Isometry3d change = seed.inverse() * r.transform;
        correction_m += change.translation().norm();
        correction_deg += Eigen::AngleAxisd(change.rotation()).angle() * 180.0 / M_PI;
        rms += r.rms;
        refined = previous_refined.matmul(FromIsometry(r.transform));
      }
      labels.frames[static_cast<std::size_t>(i)]["pose_refined"] = refined;
      previous_cloud = cloud;
      previous_given = f.pose;
      previous_refined = refined;
      if (context.progress) context.progress(i + 1, scene.size());
    }
    if (scene.size() > 1) {
      const double pairs = static_cast<double>(scene.size() - 1);
      TEFLOW_LOG(kInfo) << "segmenter/icp_poses: " << scene.name()
                        << ": mean change of the relative pose " << correction_m / pairs << " m, "
                        << correction_deg / pairs << " deg; point-to-plane RMS " << rms / pairs
                        << " m";
    }
  }

 private:
  // Points within the range, one centroid per voxel: [V, 3] float64.
  torch::Tensor Reduce(const torch::Tensor& points) const {
    const torch::Tensor p = points.to(torch::kFloat64);
    const torch::Tensor r = p.norm(2, 1);
    const torch::Tensor kept = p.index({(r > options_.min_range()) & (r < options_.max_range())});
    const Voxelization v = Voxelize(kept, {options_.voxel(), options_.voxel(), options_.voxel()});
    const torch::Tensor valid = v.point_voxel >= 0;
    const torch::Tensor sums =
        torch::zeros({v.coords.size(0), 3}, torch::kFloat64)
            .index_add_(0, v.point_voxel.index({valid}), kept.index({valid}));
    return sums / v.counts.unsqueeze(1).to(torch::kFloat64);
  }
  static Eigen::Isometry3d ToIsometry(const torch::Tensor& m) {
    const auto a = m.accessor<double, 2>();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) t.linear()(r, c) = a[r][c];
      t.translation()(r) = a[r][3];
    }
    return t;
  }
  static torch::Tensor FromIsometry(const Eigen::Isometry3d& t) {
    torch::Tensor m = torch::eye(4, torch::kFloat64);
    auto a = m.accessor<double, 2>();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a[r][c] = t.linear()(r, c);
      a[r][3] = t.translation()(r);
    }
    return m;
  }

  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::IcpPoses,
    teflow::Segmenter,
    "icp_poses",
    "pose refinement by frame-to-frame point-to-plane ICP (Ceres) -> pose_refined, for DUFOMap");
