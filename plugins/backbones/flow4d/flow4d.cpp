// backbone/flow4d — Flow4D (reference networks-losses-training.md §2): time as a fourth sparse
// dimension.
//   1. every frame of [t−h … t−1, t, t+1] gets a time index τ = 0 … T−1 (T = num_frames) and is
//      voxelized and encoded by the pillar feature net separately (C = model_size);
//   2. the rows of all frames form one 4-D sparse tensor (b, x, y, z, τ), shape [X, Y, Z, T];
//   3. Network_4D (STDB blocks, teflow/plugins/backbones/flow4d/network_4d.hpp);
//   4. the rows with τ = T − 2 (frame t) feed Point_head with the points' PFN features →
//      residual flow of frame t's kept points (0 outside the grid).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "network_4d.hpp"
#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/nn/pillar_feature_net.hpp"
#include "teflow/nn/point_head.hpp"

namespace teflow::plugins {

struct Flow4DOptions {
  TEFLOW_ARG(int64_t, num_frames) = 5;
  TEFLOW_ARG(std::vector<double>, voxel_size) = {0.2, 0.2, 0.2};
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-51.2, -51.2, -3.2, 51.2, 51.2, 3.2};
  TEFLOW_ARG(int64_t, model_size) = 16;
  // The size each profile gives Flow4D over the defaults above (teflow/run/model_sizes.hpp): on
  // every profile the range DeltaFlow's size uses, so that tab:diff_backbone's rows see the same
  // points; `paper` keeps the reference's 0.2 m voxels and widths.
  static constexpr const char* kProfileSizes = R"(
smoke:
  voxel_size: [0.6, 0.6, 0.375]
  point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]
  model_size: 4
cpu:
  voxel_size: [0.3, 0.3, 0.3]
  point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
  model_size: 8
paper:
  voxel_size: [0.2, 0.2, 0.2]
  point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]
  model_size: 16
)";
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v, num_frames, "frames per window: t+1, t and num_frames − 2 past frames (reference: 5)");
    TEFLOW_FIELD(v, voxel_size, "voxel edge per axis, metres (reference: 0.2)");
    TEFLOW_FIELD(
        v, point_cloud_range, "[x_min, y_min, z_min, x_max, y_max, z_max] in frame t+1, metres");
    TEFLOW_FIELD(
        v,
        model_size,
        "base width m: PFN and head width; the network uses m, 2m, 4m, 8m (reference: 16)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, num_frames_ >= 2, num_frames, ">= 2 (t and t+1)");
    TEFLOW_REQUIRE(c, model_size_ >= 1, model_size, ">= 1");
  }
};

class Flow4D final : public Backbone {
 public:
  using Options = Flow4DOptions;
  static constexpr const char* kOwner = "backbone/flow4d";

  explicit Flow4D(const Options& options)
      : options_(options),
        grid_(sparse::VoxelGrid::FromOptions(
            options.voxel_size(), options.point_cloud_range(), kOwner)) {
    grid_.RequireAtLeast({16, 16, 8}, kOwner, "four poolings of x and y and three of z");
    const int64_t m = options_.model_size();
    encoder_ = register_module("encoder", sparse::PillarFeatureNet(m, grid_));
    network_ = register_module("network", flow4d::Network4D(m));
    head_ = register_module("head", sparse::PointHead(m, m));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(options_.num_frames(), options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    const int64_t frames = options_.num_frames();
    const int64_t target_tau = frames - 2;
    std::vector<torch::Tensor> coords, features;
    std::vector<sparse::EncodedFrame> targets;
    std::vector<torch::Tensor> target_rows;  // row of each kept frame-t point in the 4-D tensor
    // Every window's frames encoded in one pass, per window in the order τ = 0, 1, …
    std::vector<torch::Tensor> points;
    for (const Window& win : batch.windows) {
      for (int64_t tau = 0; tau < frames; ++tau) {
        const int k = static_cast<int>(target_tau - tau);  // offset of frame τ relative to t
        points.push_back(k == 0 ? win.points : RequireFrame(win, -k, kOwner).points);
      }
    }
    std::vector<sparse::EncodedFrame> all = encoder_->forward_frames(points);
    int64_t offset = 0;
    for (std::size_t s = 0; s < batch.size(); ++s) {
      for (int64_t tau = 0; tau < frames; ++tau) {
        sparse::EncodedFrame e =
            std::move(all[static_cast<std::size_t>(static_cast<int64_t>(s) * frames + tau)]);
        const int64_t v = e.voxel_coords.size(0);
        coords.push_back(torch::cat({torch::full({v, 1}, static_cast<int32_t>(s), torch::kInt32),
                                     e.voxel_coords,
                                     torch::full({v, 1}, static_cast<int32_t>(tau), torch::kInt32)},
                                    1));
        features.push_back(e.voxel_features);
        if (tau == target_tau) {
          target_rows.push_back(e.kept_voxel + offset);
          targets.push_back(std::move(e));
        }
        offset += v;
      }
    }
    if (offset == 0) return head_->Residuals({}, targets, target_rows, batch);
    std::vector<int64_t> shape = grid_.Shape();
    shape.push_back(frames);
    const sparse::SparseTensor input = sparse::SparseTensor::Create(
        torch::cat(features), torch::cat(coords), shape, static_cast<int64_t>(batch.size()));
    return head_->Residuals(network_->forward(input).features, targets, target_rows, batch);
  }

 private:
  Options options_;
  sparse::VoxelGrid grid_;
  sparse::PillarFeatureNet encoder_{nullptr};
  flow4d::Network4D network_{nullptr};
  sparse::PointHead head_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::Flow4D,
    teflow::Backbone,
    "flow4d",
    "Flow4D: time as a fourth sparse dimension with spatio-temporal decomposition blocks");
