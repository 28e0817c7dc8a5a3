// backbone/fastflow3d — FastFlow3D (ZeroFlow's student; reference networks-losses-training.md §3):
// a dense pillar network over two frames.
//   1–3. the dense pillar trunk (teflow/nn/dense_pillars.hpp) over [t, t+1]: frame t (pc0,
//      already in frame t+1's coordinates) and frame t+1 (pc1) encoded separately by the pillar
//      feature net (C = feature_channels) on a grid one voxel high, scattered into pseudo-images
//      [C, ny, nx], and the pillar U-Net over them → V [2C, ny, nx];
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
#include "teflow/nn/dense_pillars.hpp"

namespace teflow::plugins {

// The options are the dense pillar trunk's (teflow/nn/dense_pillars.hpp), the references' defaults.
struct FastFlow3DOptions : sparse::DensePillarOptions {};

class FastFlow3D final : public Backbone {
 public:
  using Options = FastFlow3DOptions;
  static constexpr const char* kOwner = "backbone/fastflow3d";
  static constexpr int64_t kOffsetChannels = 128;
  static constexpr int64_t kHiddenChannels = 32;

  explicit FastFlow3D(const Options& options) : options_(options) {
    trunk_ =
        register_module("trunk", sparse::DensePillarNet(options_, std::vector<int>{0, 1}, kOwner));
    offset_encoder_ = register_module("offset_encoder", torch::nn::Linear(3, kOffsetChannels));
    hidden_ = register_module(
        "hidden", torch::nn::Linear(2 * trunk_->channels() + kOffsetChannels, kHiddenChannels));
    output_ = register_module("output", torch::nn::Linear(kHiddenChannels, 3));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(2, options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    return trunk_->Decode(batch, [&](const sparse::DensePillarPoints& p) {
      // [pc0 image; pc1 image] ‖ U-Net ‖ offset embedding → Linear → GELU → Linear.
      const torch::Tensor features = torch::cat({p.images, p.grid, offset_encoder_(p.offsets)}, 1);
      return output_(torch::gelu(hidden_(features)));
    });
  }

 private:
  Options options_;
  sparse::DensePillarNet trunk_{nullptr};
  torch::nn::Linear offset_encoder_{nullptr}, hidden_{nullptr}, output_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::FastFlow3D,
              teflow::Backbone,
              "fastflow3d",
              "FastFlow3D: two frames' pillar pseudo-images through a dense U-Net and a linear "
              "per-point decoder (ZeroFlow's student)");
