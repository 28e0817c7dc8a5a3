// backbone/deltaflow — DeltaFlow (the TeFlow backbone; reference networks-losses-training.md §1):
//   1. every frame (t+1, t, t−1 … t−h, all in frame t+1's coordinates) is voxelized and encoded by
//      the pillar feature net into voxel features F_τ [V_τ, C] (C = planes[0]);
//   2. the Δ scheme on the union U of all frames' voxels (zero features where a frame is absent):
//        Δ(v) = (1/T) Σ_{τ=0}^{T−1} decay^τ · (F_{t+1}(v) − F_τ(v)),  τ = 0 is t, T = num_frames −
//        1;
//   3. MinkUNet(planes, num_layer) on Δ → [ΣU, planes[9]] on the same sites;
//   4. Point_head per sample: [backbone feature at the point's voxel; its PFN feature] → residual
//      flow [N_kept, 3] of frame t's kept points (0 for points outside the grid).
#include <torch/torch.h>

#include <iterator>
#include <string>
#include <vector>

#include "delta_scheme.hpp"
#include "minkunet.hpp"
#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/nn/pillar_feature_net.hpp"
#include "teflow/nn/point_head.hpp"

namespace teflow::plugins {

struct DeltaFlowOptions {
  TEFLOW_ARG(int64_t, num_frames) = 5;
  TEFLOW_ARG(std::vector<double>, voxel_size) = {0.15, 0.15, 0.15};
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-38.4, -38.4, -3.0, 38.4, 38.4, 3.0};
  TEFLOW_ARG(std::vector<int64_t>, planes) = {16, 32, 64, 128, 256, 256, 128, 64, 32, 16};
  TEFLOW_ARG(std::vector<int64_t>, num_layer) = {2, 2, 2, 2, 2, 2, 2, 2, 2};
  TEFLOW_ARG(double, decay_factor) = 0.4;
  // The size each profile gives DeltaFlow over the defaults above (teflow/run/model_sizes.hpp);
  // `paper` restates the defaults (the paper's) so that every run's config.yaml records them.
  static constexpr const char* kProfileSizes = R"(
smoke:   # 64 x 64 x 16 voxels, widths 4-8: seconds per variant
  voxel_size: [0.6, 0.6, 0.375]   # z: 16 voxels, the least four stride-2 levels keep
  point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]
  planes: [4, 8, 8, 8, 8, 8, 8, 8, 8, 4]
cpu:     # 256 x 256 x 20 voxels of 0.3 m, widths 8-32: the main job on 2 cores
  voxel_size: [0.3, 0.3, 0.3]
  point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
  planes: [8, 16, 32, 32, 32, 32, 32, 32, 16, 8]
paper:   # 512 x 512 x 40 voxels of 0.15 m, the full widths
  voxel_size: [0.15, 0.15, 0.15]
  point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
  planes: [16, 32, 64, 128, 256, 256, 128, 64, 32, 16]
)";
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v, num_frames, "frames per window: t+1, t and num_frames − 2 past frames (paper: 5)");
    TEFLOW_FIELD(v, voxel_size, "voxel edge per axis, metres (paper: 0.15)");
    TEFLOW_FIELD(
        v, point_cloud_range, "[x_min, y_min, z_min, x_max, y_max, z_max] in frame t+1, metres");
    TEFLOW_FIELD(
        v,
        planes,
        "10 widths: PFN/input, conv_input, stages 1–4, up 1–4 (the last is the head's voxel "
        "width)");
    TEFLOW_FIELD(v,
                 num_layer,
                 "9 Res-block counts: stages 1–4, up 1–4 (the 9th is unused, as in the reference)");
    TEFLOW_FIELD(v, decay_factor, "weight decay^τ of frame t−τ in Δ (paper: 0.4)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, num_frames_ >= 2, num_frames, ">= 2 (t and t+1)");
    c.Require(planes_.size() == 10, "planes", planes_.size(), "10 entries");
    for (int64_t p : planes_) c.Require(p >= 1, "planes", p, "every width >= 1");
    c.Require(num_layer_.size() == 9, "num_layer", num_layer_.size(), "9 entries");
    for (int64_t n : num_layer_) c.Require(n >= 1, "num_layer", n, "every count >= 1");
    TEFLOW_REQUIRE(c, decay_factor_ > 0 && decay_factor_ <= 1, decay_factor, "in (0, 1]");
  }
};

class DeltaFlow final : public Backbone {
 public:
  using Options = DeltaFlowOptions;
  static constexpr const char* kOwner = "backbone/deltaflow";

  explicit DeltaFlow(const Options& options)
      : options_(options),
        grid_(sparse::VoxelGrid::FromOptions(
            options.voxel_size(), options.point_cloud_range(), kOwner)) {
    grid_.RequireAtLeast({16, 16, 16}, kOwner, "four stride-2 levels");
    const auto& planes = options_.planes();
    encoder_ = register_module("encoder", sparse::PillarFeatureNet(planes[0], grid_));
    unet_ = register_module("unet", deltaflow::MinkUNet(planes, options_.num_layer()));
    head_ = register_module("head", sparse::PointHead(planes[9], planes[0]));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(options_.num_frames(), options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    const int64_t frames = options_.num_frames() - 1;  // T: t and the past frames
    std::vector<torch::Tensor> coords, delta;
    std::vector<sparse::EncodedFrame> targets;  // frame t of every window
    std::vector<torch::Tensor> target_rows;     // union row of each kept frame-t point
    // Every window's frames encoded in one pass, per window in the order t+1, t, t−1, …
    std::vector<torch::Tensor> points;
    for (const Window& win : batch.windows) {
      points.push_back(RequireFrame(win, +1, kOwner).points);
      points.push_back(win.points);
      for (int k = 1; k < frames; ++k) points.push_back(RequireFrame(win, -k, kOwner).points);
    }
    std::vector<sparse::EncodedFrame> all = encoder_->forward_frames(points);
    int64_t offset = 0;
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const auto first = static_cast<std::ptrdiff_t>(s) * (frames + 1);
      sparse::EncodedFrame next = std::move(all[first]);
      std::vector<sparse::EncodedFrame> encoded(
          std::make_move_iterator(all.begin() + first + 1),
          std::make_move_iterator(all.begin() + first + 1 + frames));
      sparse::DeltaVoxels d = sparse::ComputeDelta(next, encoded, options_.decay_factor());
      const int64_t size = d.coords.size(0);
      delta.push_back(d.features);
      coords.push_back(torch::cat(
          {torch::full({size, 1}, static_cast<int32_t>(s), torch::kInt32), d.coords}, 1));
      target_rows.push_back(d.frame_rows[0].index_select(0, encoded[0].kept_voxel) + offset);
      targets.push_back(std::move(encoded[0]));
      offset += size;
    }
    if (offset == 0) return head_->Residuals({}, targets, target_rows, batch);
    const sparse::SparseTensor input = sparse::SparseTensor::Create(
        torch::cat(delta), torch::cat(coords), grid_.Shape(), static_cast<int64_t>(batch.size()));
    return head_->Residuals(unet_->forward(input).features, targets, target_rows, batch);
  }

 private:
  Options options_;
  sparse::VoxelGrid grid_;
  sparse::PillarFeatureNet encoder_{nullptr};
  deltaflow::MinkUNet unet_{nullptr};
  sparse::PointHead head_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::DeltaFlow,
    teflow::Backbone,
    "deltaflow",
    "DeltaFlow: the Δ scheme over past frames and a sparse MinkUNet (the TeFlow backbone)");
