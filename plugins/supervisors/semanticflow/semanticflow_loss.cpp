// supervisor/semanticflow — SemanticFlow's objective (YQChen8/SemanticFlow's seflowLoss with its
// README's weights), for backbone/semanticflow's flow and instance masks. Per window, with frame
// t's points p (in t+1's coordinates), residual flow f, frame t+1's points q, instance masks M
// [N, K] (the backbone's extra output "instance_masks") and the label chain's labels
// (teflow/losses/window_labels.hpp), the window's terms are
//   chamfer          CD_τ(p + f, q), τ = 4 m² (0 when no pair is within τ);
//   dynamic_chamfer  CD_τ(p[dyn] + f[dyn], q[dyn]) when both frames have more than
//                    `min_dynamic_points` dynamic points, else 0;
//   static_flow      mean_{static} ‖f‖₂;
//   dynamic_cluster  SeFlow's moved-cluster term over the window (teflow/losses/seflow_terms.hpp);
//   rigid, smooth, mask, bf_mask, fg_consistent   on M (teflow/losses/instance_mask_terms.hpp),
//                    with the slot labels InstanceSlotLabels(window, K);
// and each term of the objective is the SUM of the windows' (the reference's trainer adds its
// per-sample losses). Default weights: the reference README's run (1, 1, 1, 1, 1, 0.5, 0, 0.1, 5).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/losses/instance_mask_terms.hpp"
#include "teflow/losses/seflow_terms.hpp"

namespace teflow::plugins {

struct SemanticFlowWeights {
  TEFLOW_ARG(double, chamfer) = 1.0;
  TEFLOW_ARG(double, dynamic_chamfer) = 1.0;
  TEFLOW_ARG(double, static_flow) = 1.0;
  TEFLOW_ARG(double, dynamic_cluster) = 1.0;
  TEFLOW_ARG(double, rigid) = 1.0;
  TEFLOW_ARG(double, smooth) = 0.5;
  TEFLOW_ARG(double, mask) = 0.0;
  TEFLOW_ARG(double, bf_mask) = 0.1;
  TEFLOW_ARG(double, fg_consistent) = 5.0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, chamfer, "weight of the chamfer term");
    TEFLOW_FIELD(v, dynamic_chamfer, "weight of the dynamic chamfer");
    TEFLOW_FIELD(v, static_flow, "weight of the static term");
    TEFLOW_FIELD(v, dynamic_cluster, "weight of SeFlow's moved-cluster term");
    TEFLOW_FIELD(v, rigid, "weight of the masks' rigid-motion term");
    TEFLOW_FIELD(v, smooth, "weight of the masks' kNN and ball smoothness");
    TEFLOW_FIELD(v, mask, "weight of the focal loss of the masks against the slot labels");
    TEFLOW_FIELD(v, bf_mask, "weight of the background/foreground focal loss on slot 0");
    TEFLOW_FIELD(v, fg_consistent, "weight of the far-apart foreground points' mask similarity");
  }
  void Validate(OptionsCheck& c) const {
    for (const auto& [key, value] : {std::pair<const char*, double>{"chamfer", chamfer_},
                                     {"dynamic_chamfer", dynamic_chamfer_},
                                     {"static_flow", static_flow_},
                                     {"dynamic_cluster", dynamic_cluster_},
                                     {"rigid", rigid_},
                                     {"smooth", smooth_},
                                     {"mask", mask_},
                                     {"bf_mask", bf_mask_},
                                     {"fg_consistent", fg_consistent_}}) {
      c.Require(value >= 0, std::string("weights.") + key, value, "weights >= 0");
    }
  }
};

struct SemanticFlowLossOptions {
  TEFLOW_ARG(double, truncate) = 4.0;
  TEFLOW_ARG(int64_t, min_dynamic_points) = 256;
  TEFLOW_ARG(int64_t, smooth_max_points) = 16384;
  TEFLOW_ARG(int64_t, fg_max_points) = 1024;
  TEFLOW_ARG(double, fg_distance) = 6.0;
  TEFLOW_ARG(SemanticFlowWeights, weights) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, truncate, "chamfer truncation (squared metres)");
    TEFLOW_FIELD(
        v, min_dynamic_points, "dynamic terms: dynamic points needed in frame t and in frame t+1");
    TEFLOW_FIELD(v, smooth_max_points, "smoothness: points per window (evenly spaced subset)");
    TEFLOW_FIELD(v, fg_max_points, "consistency: foreground points per window (evenly spaced)");
    TEFLOW_FIELD(v, fg_distance, "consistency: pairs farther apart than this (metres) count");
    TEFLOW_FIELD(v, weights, "term weights (the reference README's run)");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, truncate_ > 0, truncate, "truncate > 0");
    TEFLOW_REQUIRE(c, min_dynamic_points_ >= 0, min_dynamic_points, ">= 0");
    TEFLOW_REQUIRE(c, smooth_max_points_ >= 1, smooth_max_points, ">= 1");
    TEFLOW_REQUIRE(c, fg_max_points_ >= 2, fg_max_points, ">= 2");
    TEFLOW_REQUIRE(c, fg_distance_ > 0, fg_distance, "> 0");
    weights_.Validate(c);
  }
};

class SemanticFlowLoss final : public Supervisor {
 public:
  using Options = SemanticFlowLossOptions;
  static constexpr const char* kName = "supervisor/semanticflow";
  static constexpr const char* kMasks = "instance_masks";
  explicit SemanticFlowLoss(const Options& options) : options_(options) {}

  SupervisorNeeds Needs() const override {
    SupervisorNeeds needs = SupervisorNeeds::WithLabels({+1});
    needs.extra_outputs = {kMasks};
    return needs;
  }

  std::vector<LossTerm> Compute(const Batch&, const std::vector<torch::Tensor>&) override {
    throw ConfigError(std::string(kName) + " reads the backbone's extra output '" + kMasks +
                      "' (ComputeWithExtras); train it with backbone/semanticflow");
  }

  std::vector<LossTerm> ComputeWithExtras(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow,
                                          const ExtraOutputs& extras) override {
    return Run(batch, flow, &ExtraOutput(extras, kMasks, batch, kName), nullptr);
  }

  Supervision InspectWithExtras(const Batch& batch,
                                const std::vector<torch::Tensor>& flow,
                                const ExtraOutputs& extras) override {
    Supervision out;
    out.terms = Run(batch, flow, &ExtraOutput(extras, kMasks, batch, kName), &out.clusters);
    return out;
  }

  // The moved-cluster targets do not depend on the masks: the target stage needs no extras.
  std::vector<ClusterSupervision> Targets(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow) override {
    std::vector<ClusterSupervision> clusters;
    Run(batch, flow, nullptr, &clusters);
    return clusters;
  }

 private:
  // Without `masks`, only the SeFlow terms (the mask terms are left out).
  std::vector<LossTerm> Run(const Batch& batch,
                            const std::vector<torch::Tensor>& flow,
                            const std::vector<torch::Tensor>* masks,
                            std::vector<ClusterSupervision>* inspect) const {
    RequireFlowPerWindow(kName, batch, flow);
    const auto options = flow.empty() ? torch::TensorOptions() : flow.front().options();
    const auto zero = [&] { return torch::zeros({}, options); };
    torch::Tensor chamfer = zero(), dynamic_chamfer = zero(), static_flow = zero(),
                  dynamic_cluster = zero(), rigid = zero(), smooth = zero(), mask = zero(),
                  bf_mask = zero(), fg_consistent = zero();
    MaskSmoothnessOptions smoothness;
    smoothness.max_points = options_.smooth_max_points();
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const Window& win = batch.windows[s];
      const torch::Tensor& f = flow[s];
      MovedClusterTerm moved(options_.truncate(), inspect);
      const SeflowWindowTerms t = SeflowTermsOfWindow(
          kName, s, win, f, options_.truncate(), options_.min_dynamic_points(), moved);
      chamfer = chamfer + t.chamfer;
      static_flow = static_flow + t.static_flow;
      if (t.qualifies) {
        dynamic_chamfer = dynamic_chamfer + t.dynamic_chamfer;
        dynamic_cluster = dynamic_cluster + moved.Loss(options);
      }
      const torch::Tensor p = win.points.to(f.scalar_type());
      if (masks == nullptr || p.size(0) == 0) continue;
      const torch::Tensor& m = (*masks)[s];
      if (m.dim() != 2 || m.size(1) < 2) {
        throw ShapeError(std::string(kName) + ": instance masks of window " + std::to_string(s) +
                         " are " + c10::str(m.sizes()) + "; expected [N, K >= 2]");
      }
      const torch::Tensor labels = InstanceSlotLabels(win, m.size(1));
      rigid = rigid + RigidMaskTerm(p, f, m);
      smooth = smooth + MaskSmoothnessTerm(p, m, smoothness);
      mask = mask + MaskFocalTerm(m, labels);
      bf_mask = bf_mask + BackgroundFocalTerm(m, labels);
      fg_consistent = fg_consistent + ForegroundConsistencyTerm(
                                          p, m, options_.fg_max_points(), options_.fg_distance());
    }
    const auto& w = options_.weights();
    std::vector<LossTerm> terms = {{"chamfer", chamfer, w.chamfer()},
                                   {"dynamic_chamfer", dynamic_chamfer, w.dynamic_chamfer()},
                                   {"static_flow", static_flow, w.static_flow()},
                                   {"dynamic_cluster", dynamic_cluster, w.dynamic_cluster()}};
    if (masks == nullptr) return terms;
    terms.insert(terms.end(),
                 {{"rigid", rigid, w.rigid()},
                  {"smooth", smooth, w.smooth()},
                  {"mask", mask, w.mask()},
                  {"bf_mask", bf_mask, w.bf_mask()},
                  {"fg_consistent", fg_consistent, w.fg_consistent()}});
    return terms;
  }

  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::SemanticFlowLoss,
              teflow::Supervisor,
              "semanticflow",
              "SemanticFlow: SeFlow's four terms plus rigid, smoothness, mask, background and "
              "consistency terms on backbone/semanticflow's instance masks");
