// backbone/semanticflow — SemanticFlow's network (Chen et al.; YQChen8/SemanticFlow's DeFlow with
// MaskConvGRUDecoder): DeFlow over [t, t+1] with a second head that softly assigns every point to
// one of K instance slots.
//   1–3. the dense pillar trunk (teflow/nn/dense_pillars.hpp) over [t, t+1] → P = 2C channels;
//   4. per kept frame-t point, DeFlow's GRU decoder (teflow/nn/point_gru_decoder.hpp):
//      state s = [h; x] [M, 3P] after num_iters steps, flow = Linear(P/2 → 3)(GELU(Linear(3P →
//      P/2)(s))) [M, 3];
//   5. the mask head: masks = softmax(Linear(3P → K)(s)) [M, K] float32, rows summing to 1 (slot 0
//      is the background the supervisor's bf_mask term trains).
// Outputs: the residual flow [N, 3] (0 outside the grid) and the extra output "instance_masks"
// [N, K] float32 (teflow/api/extra_outputs.hpp): the points outside the grid get slot 0 with
// probability 1, a constant. supervisor/semanticflow reads it.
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

// The dense pillar trunk's options and sizes per profile (teflow/nn/dense_pillars.hpp) and the
// decoder's; the defaults are the reference's.
struct SemanticFlowOptions : sparse::DensePillarOptions {
  TEFLOW_ARG(int64_t, num_iters) = 4;
  TEFLOW_ARG(int64_t, instance_slots) = 64;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v,
                 num_iters,
                 "GRU steps of the decoder (reference: MaskConvGRUDecoder 4, its README's run 2)");
    TEFLOW_FIELD(v, instance_slots, "K, the mask head's instance slots, slot 0 = background");
    DensePillarOptions::Visit(v);
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, num_iters_ >= 1, num_iters, ">= 1");
    TEFLOW_REQUIRE(c, instance_slots_ >= 2, instance_slots, ">= 2 (the background and an object)");
    DensePillarOptions::Validate(c);
  }
};

class SemanticFlow final : public Backbone {
 public:
  using Options = SemanticFlowOptions;
  static constexpr const char* kOwner = "backbone/semanticflow";
  static constexpr const char* kMasks = "instance_masks";

  explicit SemanticFlow(const Options& options) : options_(options) {
    trunk_ = register_module(
        "trunk", sparse::DensePillarNet(options_, std::vector<int>{0, 1}, std::string(kOwner)));
    decoder_.emplace(*this, trunk_->channels(), options_.num_iters());
    classifier_ = register_module(
        "classifier", torch::nn::Linear(decoder_->state_channels(), options_.instance_slots()));
  }

  BackboneNeeds Needs() const override {
    return BackboneNeeds::ForFrames(2, options_.point_cloud_range());
  }

  std::vector<std::string> ExtraOutputNames() const override { return {kMasks}; }

  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    return ForwardWithExtras(batch).flow;
  }

  BackboneOutputs ForwardWithExtras(const Batch& batch) override {
    const std::vector<sparse::DensePillarPoints> points = trunk_->forward(batch);
    std::vector<torch::Tensor> kept_masks(batch.size());
    BackboneOutputs out;
    out.flow =
        trunk_->Decode(batch, points, [&](const sparse::DensePillarPoints& p, std::size_t s) {
          const torch::Tensor state = decoder_->State(p);
          kept_masks[s] = torch::softmax(classifier_(state), 1);
          return decoder_->Flow(state);
        });
    std::vector<torch::Tensor>& masks = out.extras[kMasks];
    const int64_t k = options_.instance_slots();
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const int64_t n = batch.windows[s].points.size(0);
      const auto opts = out.flow[s].options();
      torch::Tensor background = torch::zeros({n, k}, opts);
      if (n > 0) background.select(1, 0).fill_(1.0);
      masks.push_back(kept_masks[s].defined()
                          ? background.index_copy(0, points[s].kept, kept_masks[s])
                          : background);
    }
    return out;
  }

 private:
  Options options_;
  sparse::DensePillarNet trunk_{nullptr};
  std::optional<sparse::PointGruDecoder> decoder_;
  torch::nn::Linear classifier_{nullptr};
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::SemanticFlow,
              teflow::Backbone,
              "semanticflow",
              "SemanticFlow's network: DeFlow over [t, t+1] with a mask head assigning every "
              "point to K instance slots (extra output instance_masks)");
