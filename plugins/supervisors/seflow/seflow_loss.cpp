// supervisor/seflow — the two-frame SeFlow objective (Zhang et al., ECCV 2024) as OpenSceneFlow's
// seflowLoss computes it (reference/networks-losses-training.md §4.3). Per window, with frame t's
// points p (in t+1's coordinates), residual flow f, frame t+1's points q, and labels as in
// teflow/losses/window_labels.hpp:
//   chamfer          = CD_τ(p + f, q), τ = 4 m², averaged over the windows;
//   dynamic_chamfer  = CD_τ(p[dyn] + f[dyn], q[dyn]) over the windows with more than
//                      `min_dynamic_points` dynamic points on both sides (0 when none qualifies);
//   static_flow      = Σ over windows of mean_{static} ‖f‖₂ (a SUM over the batch, as the
//   reference); dynamic_cluster  = in the qualifying windows, for every cluster C: its points
//   sorted by their
//                      squared NN distance d to q (p without flow), the first whose NN is dynamic
//                      gives the target m_C = NN(p) − p; every point of C adds ‖f_i − m_C‖₂, the
//                      mean over all such points of the batch. No cluster with a target but a
//                      qualifying window: the mean of d ≤ τ there (a constant, the reference's
//                      fallback); otherwise 0.
#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/losses/seflow_terms.hpp"

namespace teflow::plugins {

class SeflowLoss final : public InspectableSupervisor {
 public:
  using Options = SeflowOptions;
  explicit SeflowLoss(const Options& options) : options_(options) {}

  SupervisorNeeds Needs() const override { return SupervisorNeeds::WithLabels({+1}); }

 private:
  std::vector<LossTerm> Run(const Batch& batch,
                            const std::vector<torch::Tensor>& flow,
                            std::vector<ClusterSupervision>* inspect) const override {
    RequireFlowPerWindow("supervisor/seflow", batch, flow);
    const auto options = flow.empty() ? torch::TensorOptions() : flow.front().options();
    torch::Tensor chamfer = torch::zeros({}, options), dynamic_chamfer = torch::zeros({}, options),
                  static_flow = torch::zeros({}, options);
    MovedClusterTerm moved(options_.truncate(), inspect);
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const SeflowWindowTerms t = SeflowTermsOfWindow("supervisor/seflow",
                                                      s,
                                                      batch.windows[s],
                                                      flow[s],
                                                      options_.truncate(),
                                                      options_.min_dynamic_points(),
                                                      moved);
      chamfer = chamfer + t.chamfer;
      static_flow = static_flow + t.static_flow;
      if (t.qualifies) dynamic_chamfer = dynamic_chamfer + t.dynamic_chamfer;
    }
    const double windows = static_cast<double>(std::max<std::size_t>(1, batch.size()));
    const auto& w = options_.weights();
    return {{"chamfer", chamfer / windows, w.chamfer()},
            {"dynamic_chamfer",
             moved.qualifying() > 0 ? dynamic_chamfer / static_cast<double>(moved.qualifying())
                                    : dynamic_chamfer,
             w.dynamic_chamfer()},
            {"static_flow", static_flow, w.static_flow()},
            {"dynamic_cluster", moved.Loss(options), w.dynamic_cluster()}};
  }

  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::SeflowLoss,
    teflow::Supervisor,
    "seflow",
    "SeFlow two-frame self-supervision: chamfer, dynamic chamfer, static and moved-cluster terms");
