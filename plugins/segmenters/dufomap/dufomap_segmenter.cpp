// segmenter/dufomap — DUFOMap dynamic-point labels ("dufo") for every frame of a scene, the way
// OpenSceneFlow's process.py makes them (reference/labels-dufomap-hdbscan.md §5):
//   0. the poses: an earlier link's "pose_refined" (segmenter/icp_poses) when present, else the
//   stored ones;
//   1. poses normalised to the scene's first frame (pose_i' = pose_0⁻¹ · pose_i, float64);
//   2. every frame integrated into one map (dufomap_core.hpp), its points in world coordinates
//      with the pose translation as ray origin, restricted to min_range < ‖p‖ < max_range
//      (3-D, sensor frame; 2 m and 50 m);
//   3. only then every frame segmented, all its points: dufo = 1 iff the point's voxel was ever
//      seen free; ground points (ground_mask) are set to 0, as the reference stores them.
// Defaults are OpenSceneFlow's training-label settings: resolution 0.15 m, d_s 0.2 m, d_p 1 voxel
// (the DUFOMap paper's own configuration is 0.1 m). The reference's optional map clustering
// (setCluster) is not reproduced: its effect on the per-point labels is not documented.
#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "dufomap_core.hpp"
#include "teflow/api/segmenter.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/parallel.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow::plugins {

struct DufomapOptions {
  TEFLOW_ARG(double, resolution) = 0.15;
  TEFLOW_ARG(double, d_s) = 0.2;
  TEFLOW_ARG(int64_t, d_p) = 1;
  TEFLOW_ARG(bool, hit_extension) = true;
  TEFLOW_ARG(bool, ray_passthrough_hits) = false;
  TEFLOW_ARG(double, min_range) = 2.0;
  TEFLOW_ARG(double, max_range) = 50.0;
  TEFLOW_ARG(double, static_within) = 0.0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, resolution, "voxel size (m)");
    TEFLOW_FIELD(
        v, d_s, "hit inflation: the last d_s metres before each hit never become void (m)");
    TEFLOW_FIELD(
        v,
        d_p,
        "unknown inflation: a void voxel's (2 d_p + 1)^3 cube must be observed free (voxels, "
        "0..4)");
    TEFLOW_FIELD(v, hit_extension, "extend each ray d_p voxels past the first hit voxel");
    TEFLOW_FIELD(v, ray_passthrough_hits, "rays continue through this scan's hit voxels");
    TEFLOW_FIELD(v, min_range, "integrate points farther than this from the sensor (m, 3-D)");
    TEFLOW_FIELD(v, max_range, "integrate points nearer than this (m, 3-D; 0 = no limit)");
    TEFLOW_FIELD(
        v,
        static_within,
        "label points nearer than this to the sensor static (m; 0 = off, as the reference)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, resolution_ > 0, resolution, "resolution > 0");
    TEFLOW_REQUIRE(c, d_s_ >= 0, d_s, "d_s >= 0");
    TEFLOW_REQUIRE(c, d_p_ >= 0 && d_p_ <= 4, d_p, "0 <= d_p <= 4");
    TEFLOW_REQUIRE(c, min_range_ >= 0, min_range, "min_range >= 0");
    TEFLOW_REQUIRE(
        c, max_range_ == 0 || max_range_ > min_range_, max_range, "0 (none) or > min_range");
    TEFLOW_REQUIRE(c, static_within_ >= 0, static_within, "static_within >= 0");
  }
};

class Dufomap final : public Segmenter {
 public:
  using Options = DufomapOptions;
  explicit Dufomap(const Options& options) : options_(options) {}

  std::vector<std::string> Consumes() const override { return {}; }
  std::vector<std::string> Produces() const override { return {"dufo"}; }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    dufo::DufoMapParams params;
    params.resolution = options_.resolution();
    params.inflate_hits_dist = options_.d_s();
    params.inflate_unknown = static_cast<int>(options_.d_p());
    params.inflate_unknown_compensation = options_.hit_extension();
    params.ray_passthrough_hits = options_.ray_passthrough_hits();
    params.threads = WorkerCount(context.threads);
    dufo::DufoMap map(params);
    const int64_t frames = scene.size();
    torch::Tensor first_inverse;
    double hits_ms = 0, rays_ms = 0, void_ms = 0;
    int64_t integrated = 0;
    for (int64_t i = 0; i < frames; ++i) {
      const Frame f = scene.Read(i);
      const torch::Tensor given = PoseOf(f, labels, i);
      CheckRigid(given, "scene " + scene.name() + ", frame " + f.key + " pose");
      if (i == 0) first_inverse = RigidInverse(given);
      const torch::Tensor pose = first_inverse.matmul(given);
      const torch::Tensor range = f.points.to(torch::kFloat64).norm(2, 1);
      torch::Tensor keep = range > options_.min_range();
      if (options_.max_range() > 0) keep &= range < options_.max_range();
      const torch::Tensor world = World(f.points.index({keep}), pose);
      const torch::Tensor origin = pose.slice(0, 0, 3).select(1, 3).contiguous();
      const dufo::ScanTiming t =
          map.Integrate(world.data_ptr<double>(), world.size(0), origin.data_ptr<double>());
      hits_ms += t.hits_ms, rays_ms += t.rays_ms, void_ms += t.void_ms;
      integrated += world.size(0);
      if (context.progress) context.progress(i + 1, 2 * frames);
    }
    if (frames > 0) {
      TEFLOW_LOG(kDebug) << "segmenter/dufomap: " << scene.name() << ": " << frames << " frames, "
                         << integrated << " points integrated; per frame: hits " << hits_ms / frames
                         << " ms, rays " << rays_ms / frames << " ms, void " << void_ms / frames
                         << " ms";
    }
    for (int64_t i = 0; i < frames; ++i) {
      const Frame f = scene.Read(i);
      const torch::Tensor pose = first_inverse.matmul(PoseOf(f, labels, i));
      const torch::Tensor world = World(f.points, pose);
      torch::Tensor dynamic = torch::zeros({f.size()}, torch::kUInt8);
      map.Segment(world.data_ptr<double>(), world.size(0), dynamic.data_ptr<uint8_t>());
      if (f.ground_mask.defined()) dynamic.masked_fill_(f.ground_mask.to(torch::kBool), 0);
      if (options_.static_within() > 0) {
        dynamic.masked_fill_(f.points.to(torch::kFloat64).norm(2, 1) < options_.static_within(), 0);
      }
      labels.frames[static_cast<std::size_t>(i)]["dufo"] = dynamic;
      if (context.progress) context.progress(frames + i + 1, 2 * frames);
    }
  }

 private:
  // The refined pose of an earlier icp_poses link when there is one, else the stored pose.
  static torch::Tensor PoseOf(const Frame& f, const SceneLabels& labels, int64_t i) {
    return labels.Has(i, "pose_refined") ? labels.At(i, "pose_refined") : f.pose;
  }
  // [N, 3] float64 contiguous: p·Rᵀ + t in float64.
  static torch::Tensor World(const torch::Tensor& points, const torch::Tensor& pose) {
    const torch::Tensor p = points.to(torch::kFloat64);
    return (p.matmul(pose.slice(0, 0, 3).slice(1, 0, 3).t()) + pose.slice(0, 0, 3).select(1, 3))
        .contiguous();
  }

  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::Dufomap,
              teflow::Segmenter,
              "dufomap",
              "DUFOMap dynamic points (ray casting into a void-aware voxel map) -> dufo");
