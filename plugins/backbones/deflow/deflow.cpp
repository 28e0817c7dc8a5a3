// backbone/deflow — DeFlow and DeFlow++ (SeFlow's and SeFlow++'s networks; reference
// networks-losses-training.md §3): the dense pillar trunk and a per-point GRU decoder.
//   1–3. the dense pillar trunk (teflow/nn/dense_pillars.hpp) over [t, t+1] (frames: 2, DeFlow)
//        or [t−1, t, t+1] (frames: 3, DeFlow++): pseudo-images of C channels per frame and the
//        pillar U-Net → P = F·C channels per pillar;
//   4. per kept frame-t point: h₀ = [the frames' pseudo-images; the U-Net's output] at its pillar
//      (2P), x = Linear(3 → P)(point − pillar centre), then num_iters GRU steps
//        z = σ(W_z [h; x]),  r = σ(W_r [h; x]),  q = tanh(W_q [r ⊙ h; x]),  h ← (1 − z) ⊙ h + z ⊙ q
//      (W: Linear(3P → 2P) with bias, the reference's 1×1 Conv1d), and the residual flow
//      Linear(3P → P/2) → GELU → Linear(P/2 → 3) on [h; x] (0 outside the grid).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/nn/dense_pillars.hpp"

namespace teflow::plugins {

// The dense pillar trunk's options (teflow/nn/dense_pillars.hpp) and the decoder's.
struct DeFlowOptions : sparse::DensePillarOptions {
  TEFLOW_ARG(int64_t, frames) = 2;
  TEFLOW_ARG(int64_t, num_iters) = 4;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, frames, "2: DeFlow over [t, t+1]; 3: DeFlow++ over [t−1, t, t+1]");
    TEFLOW_FIELD(
        v, num_iters, "GRU steps of the decoder (reference: DeFlow 4, SeFlow's run 2, DeFlow++ 2)");
    DensePillarOptions::Visit(v);
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, frames_ == 2 || frames_ == 3, frames, "2 (DeFlow) or 3 (DeFlow++)");
    TEFLOW_REQUIRE(c, num_iters_ >= 1, num_iters, ">= 1");
    DensePillarOptions::Validate(c);
  }
};

class DeFlow final : public Backbone {
 public:
  using Options = DeFlowOptions;
  static constexpr const char* kOwner = "backbone/deflow";

  explicit DeFlow(const Options& options) : options_(options) {
    const std::vector<int> frames =
        options_.frames() == 2 ? std::vector<int>{0, 1} : std::vector<int>{-1, 0, 1};
    trunk_ = register_module("trunk", sparse::DensePillarNet(options_, frames, kOwner));
    const int64_t p = trunk_->channels();
    offset_encoder_ = register_module("offset_encoder", torch::nn::Linear(3, p));
    update_ = register_module("update", torch::nn::Linear(3 * p, 2 * p));
    reset_ = register_module("reset", torch::nn::Linear(3 * p, 2 * p));
    candidate_ = register_module("candidate", torch::nn::Linear(3 * p, 2 * p));
    hidden_ = register_module("hidden", torch::nn::Linear(3 * p, p / 2));
    output_ = register_module("output", torch::nn::Linear(p / 2, 3));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(options_.frames(), options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    return trunk_->Decode(batch, [&](const sparse::DensePillarPoints& p) {
      const torch::Tensor x = offset_encoder_(p.offsets);
      torch::Tensor h = torch::cat({p.images, p.grid}, 1);
      for (int64_t i = 0; i < options_.num_iters(); ++i) {
        const torch::Tensor hx = torch::cat({h, x}, 1);
        const torch::Tensor z = torch::sigmoid(update_(hx));
        const torch::Tensor r = torch::sigmoid(reset_(hx));
        const torch::Tensor q = torch::tanh(candidate_(torch::cat({r * h, x}, 1)));
        h = (1 - z) * h + z * q;
      }
      return output_(torch::gelu(hidden_(torch::cat({h, x}, 1))));
    });
  }

 private:
  Options options_;
  sparse::DensePillarNet trunk_{nullptr};
  torch::nn::Linear offset_encoder_{nullptr}, update_{nullptr}, reset_{nullptr},
      candidate_{nullptr}, hidden_{nullptr}, output_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::DeFlow,
              teflow::Backbone,
              "deflow",
              "DeFlow (2 frames) and DeFlow++ (3 frames): pillar pseudo-images through a dense "
              "U-Net and a per-point GRU decoder (SeFlow's and SeFlow++'s networks)");
