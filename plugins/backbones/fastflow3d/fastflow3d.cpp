// backbone/fastflow3d — FastFlow3D (ZeroFlow's student; reference networks-losses-training.md §3):
// a dense pillar network over two frames.
//   1. frame t (pc0, already in frame t+1's coordinates) and frame t+1 (pc1) are encoded by the
//      pillar feature net separately (C = feature_channels) on a grid one voxel high;
//   2. each frame's pillar features are scattered into a pseudo-image [C, ny, nx];
//   3. the pillar U-Net (teflow/nn/pillar_unet.hpp) over [pc0, pc1] → V [2C, ny, nx];
//   4. per kept pc0 point, the linear decoder: [pc0 image; pc1 image](pillar) (2C) ‖ V(pillar)
//      (2C) ‖ Linear(3 → 128)(point − pillar centre) → Linear(4C + 128 → 32) → GELU →
//      Linear(32 → 3) = the residual flow (0 outside the grid).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/nn/pillar_feature_net.hpp"
#include "teflow/nn/pillar_unet.hpp"

namespace teflow::plugins {

struct FastFlow3DOptions {
  TEFLOW_ARG(std::vector<double>, voxel_size) = {0.2, 0.2, 6.0};
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-51.2, -51.2, -3.0, 51.2, 51.2, 3.0};
  TEFLOW_ARG(int64_t, feature_channels) = 32;
  TEFLOW_ARG(std::vector<int64_t>, widths) = {64, 128, 256};
  TEFLOW_ARG(std::vector<int64_t>, depths) = {4, 6, 6};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, voxel_size, "pillar edge x, y and height z, metres (reference: 0.2, 0.2, 6)");
    TEFLOW_FIELD(
        v, point_cloud_range, "[x_min, y_min, z_min, x_max, y_max, z_max] in frame t+1, metres");
    TEFLOW_FIELD(
        v, feature_channels, "pillar feature width C of each pseudo-image (reference: 32)");
    TEFLOW_FIELD(v, widths, "the U-Net's three encoder stage widths (reference: 64, 128, 256)");
    TEFLOW_FIELD(
        v, depths, "convolutions per encoder stage, the first strided (reference: 4, 6, 6)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, feature_channels_ >= 1, feature_channels, ">= 1");
    TEFLOW_REQUIRE(c, widths_.size() == 3, widths, "three stage widths");
    TEFLOW_REQUIRE(c, depths_.size() == 3, depths, "three stage depths");
    for (int64_t w : widths_) TEFLOW_REQUIRE(c, w >= 1, widths, "widths >= 1");
    for (int64_t d : depths_) TEFLOW_REQUIRE(c, d >= 1, depths, "depths >= 1");
  }
};

class FastFlow3D final : public Backbone {
 public:
  using Options = FastFlow3DOptions;
  static constexpr const char* kOwner = "backbone/fastflow3d";
  static constexpr int64_t kOffsetChannels = 128;
  static constexpr int64_t kHiddenChannels = 32;

  explicit FastFlow3D(const Options& options)
      : options_(options),
        grid_(sparse::VoxelGrid::FromOptions(
            options.voxel_size(), options.point_cloud_range(), kOwner)) {
    if (grid_.shape[2] != 1)
      throw ConfigError(std::string(kOwner) +
                        ": voxel_size z must be the whole height of point_cloud_range (pillars, "
                        "one voxel high); the grid has " +
                        std::to_string(grid_.shape[2]) + " voxels along z");
    for (int a = 0; a < 2; ++a)
      if (grid_.shape[a] % 8 != 0)
        throw ConfigError(std::string(kOwner) + ": the grid has " + std::to_string(grid_.shape[a]) +
                          " pillars along " + "xy"[a] +
                          "; the U-Net's three stride-2 stages need a multiple of 8");
    const int64_t c = options_.feature_channels();
    sparse::PillarUNetOptions unet;
    unet.frames = 2;
    unet.in_channels = c;
    for (int k = 0; k < 3; ++k) {
      unet.widths[k] = options_.widths()[k];
      unet.depths[k] = options_.depths()[k];
    }
    encoder_ = register_module("encoder", sparse::PillarFeatureNet(c, grid_));
    // The shared encoder's linear layer starts Xavier-uniform (DeltaFlow's); FastFlow3D's
    // reference keeps PyTorch's default initialisation, which reset_parameters restores.
    encoder_->linear->reset_parameters();
    unet_ = register_module("unet", sparse::PillarUNet(unet));
    offset_encoder_ = register_module("offset_encoder", torch::nn::Linear(3, kOffsetChannels));
    hidden_ = register_module(
        "hidden",
        torch::nn::Linear(2 * c + unet_->output_channels() + kOffsetChannels, kHiddenChannels));
    output_ = register_module("output", torch::nn::Linear(kHiddenChannels, 3));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(2, options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    const torch::Device device = ParameterDevice();
    const int64_t nx = grid_.shape[0], ny = grid_.shape[1];
    std::vector<torch::Tensor> points;
    for (const Window& win : batch.windows) {
      points.push_back(win.points);
      points.push_back(RequireFrame(win, +1, kOwner).points);
    }
    const std::vector<sparse::EncodedFrame> encoded = encoder_->forward_frames(points);
    std::vector<torch::Tensor> before, after;
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const sparse::EncodedFrame& e0 = encoded[2 * s];
      const sparse::EncodedFrame& e1 = encoded[2 * s + 1];
      before.push_back(sparse::ScatterPseudoImage(e0.voxel_features, e0.voxel_coords, ny, nx));
      after.push_back(sparse::ScatterPseudoImage(e1.voxel_features, e1.voxel_coords, ny, nx));
    }
    const torch::Tensor image0 = torch::stack(before), image1 = torch::stack(after);
    const torch::Tensor grid_flow = unet_->forward({image0, image1});
    const torch::Tensor centre_offset =
        torch::tensor({grid_.min[0] + grid_.voxel_size[0] / 2,
                       grid_.min[1] + grid_.voxel_size[1] / 2,
                       grid_.min[2] + grid_.voxel_size[2] / 2},
                      torch::TensorOptions().dtype(torch::kFloat32).device(device));
    const torch::Tensor voxel =
        torch::tensor({grid_.voxel_size[0], grid_.voxel_size[1], grid_.voxel_size[2]},
                      torch::TensorOptions().dtype(torch::kFloat32).device(device));
    std::vector<torch::Tensor> flow(batch.size());
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const sparse::EncodedFrame& e0 = encoded[2 * s];
      torch::Tensor residual =
          torch::zeros({batch.windows[s].points.size(0), 3}, torch::TensorOptions().device(device));
      if (e0.kept.numel() > 0) {
        const torch::Tensor pillar =
            e0.voxel_coords.index_select(0, e0.kept_voxel.to(e0.voxel_coords.device()));
        const torch::Tensor stacked = torch::cat({image0[s], image1[s]}, 0);
        const torch::Tensor kept_points =
            batch.windows[s]
                .points.index_select(0, e0.kept.to(batch.windows[s].points.device()))
                .to(device, torch::kFloat32);
        const torch::Tensor offsets =
            kept_points - (pillar.to(device, torch::kFloat32) * voxel + centre_offset);
        const torch::Tensor features = torch::cat({sparse::GatherPseudoImage(stacked, pillar),
                                                   sparse::GatherPseudoImage(grid_flow[s], pillar),
                                                   offset_encoder_(offsets)},
                                                  1);
        const torch::Tensor kept_flow = output_(torch::gelu(hidden_(features)));
        residual = residual.index_copy(0, e0.kept.to(device), kept_flow);
      }
      flow[s] = residual;
    }
    return flow;
  }

 private:
  Options options_;
  sparse::VoxelGrid grid_;
  sparse::PillarFeatureNet encoder_{nullptr};
  sparse::PillarUNet unet_{nullptr};
  torch::nn::Linear offset_encoder_{nullptr}, hidden_{nullptr}, output_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::FastFlow3D,
              teflow::Backbone,
              "fastflow3d",
              "FastFlow3D: two frames' pillar pseudo-images through a dense U-Net and a linear "
              "per-point decoder (ZeroFlow's student)");
