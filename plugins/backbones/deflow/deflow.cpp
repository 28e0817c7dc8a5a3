// backbone/deflow — DeFlow and DeFlow++ (SeFlow's and SeFlow++'s networks; reference
// networks-losses-training.md §3): the dense pillar trunk and a per-point GRU decoder.
//   1–3. the dense pillar trunk (teflow/nn/dense_pillars.hpp) over [t, t+1] (frames: 2, DeFlow)
//        or [t−1, t, t+1] (frames: 3, DeFlow++): pseudo-images of C channels per frame and the
//        pillar U-Net → P = F·C channels per pillar;
//   4. per kept frame-t point: DeFlow's GRU decoder (teflow/nn/point_gru_decoder.hpp) over the
//      frames' pseudo-images, the U-Net's output and the point's pillar offset, num_iters steps,
//      and the residual flow (0 outside the grid).
#include <torch/torch.h>

#include <optional>
#include <string>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/nn/dense_pillars.hpp"
#include "teflow/nn/point_gru_decoder.hpp"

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
    decoder_.emplace(*this, trunk_->channels(), options_.num_iters());
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(options_.frames(), options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    return trunk_->Decode(batch, [&](const sparse::DensePillarPoints& p) {
      return decoder_->Flow(decoder_->State(p));
    });
  }

 private:
  Options options_;
  sparse::DensePillarNet trunk_{nullptr};
  std::optional<sparse::PointGruDecoder> decoder_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::DeFlow,
              teflow::Backbone,
              "deflow",
              "DeFlow (2 frames) and DeFlow++ (3 frames): pillar pseudo-images through a dense "
              "U-Net and a per-point GRU decoder (SeFlow's and SeFlow++'s networks)");
