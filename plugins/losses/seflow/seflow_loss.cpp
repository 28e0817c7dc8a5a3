// supervisor/seflow — the two-frame SeFlow objective (Zhang et al., ECCV 2024) as OpenSceneFlow's
// seflowLoss computes it (reference/networks-losses-training.md §4.3). Per window, with frame t's
// points p (in t+1's coordinates), residual flow f, frame t+1's points q, and labels as in
// teflow/losses/window_labels.hpp:
//   chamfer          = CD_τ(p + f, q), τ = 4 m², averaged over the windows;
//   dynamic_chamfer  = CD_τ(p[dyn] + f[dyn], q[dyn]) over the windows with more than
//                      `min_dynamic_points` dynamic points on both sides (0 when none qualifies);
//   static_flow      = Σ over windows of mean_{static} ‖f‖₂ (a SUM over the batch, as the reference);
//   dynamic_cluster  = in the qualifying windows, for every cluster C: its points sorted by their
//                      squared NN distance d to q (p without flow), the first whose NN is dynamic
//                      gives the target m_C = NN(p) − p; every point of C adds ‖f_i − m_C‖₂, the
//                      mean over all such points of the batch. No cluster with a target but a
//                      qualifying window: the mean of d ≤ τ there (a constant, the reference's
//                      fallback); otherwise 0.
#include <string>
#include <vector>

#include <torch/torch.h>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/losses/term_weights.hpp"
#include "teflow/losses/moved_cluster_target.hpp"
#include "teflow/losses/window_labels.hpp"

namespace teflow::plugins {

struct SeflowLossOptions {
  TEFLOW_ARG(double, truncate) = 4.0;
  TEFLOW_ARG(int64_t, min_dynamic_points) = 256;
  TEFLOW_ARG(SelfSupervisedWeights, weights) = {};
  template <class V>
  void Visit(V& v) {
    v.Field("truncate", truncate_, "chamfer truncation (squared metres)");
    v.Field("min_dynamic_points", min_dynamic_points_, "dynamic terms: points needed in frame t and t+1");
    v.Field("weights", weights_, "term weights");
  }
  void Validate(OptionsCheck& c) const {
    c.Require(truncate_ > 0, "truncate", truncate_, "truncate > 0");
    c.Require(min_dynamic_points_ >= 0, "min_dynamic_points", min_dynamic_points_, ">= 0");
    weights_.Validate(c);
  }
};

class SeflowLoss final : public Supervisor {
 public:
  using Options = SeflowLossOptions;
  explicit SeflowLoss(const Options& options) : options_(options) {}

  SupervisorNeeds Needs() const override {
    SupervisorNeeds needs;
    needs.frames = {+1};
    needs.dynamic_labels = true;
    needs.cluster_labels = true;
    return needs;
  }

  std::vector<LossTerm> Compute(const Batch& batch, const std::vector<torch::Tensor>& flow) override {
    if (flow.size() != batch.size()) {
      throw ShapeError("supervisor/seflow: " + std::to_string(flow.size()) + " flows for " + std::to_string(batch.size()) + " windows");
    }
    const auto options = flow.empty() ? torch::TensorOptions() : flow.front().options();
    torch::Tensor chamfer = torch::zeros({}, options), dynamic_chamfer = torch::zeros({}, options),
                  static_flow = torch::zeros({}, options);
    int64_t qualifying = 0;
    std::vector<torch::Tensor> cluster_errors, fallback;
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const Window& win = batch.windows[s];
      const torch::Tensor& f = flow[s];
      if (f.dim() != 2 || f.size(0) != win.points.size(0) || f.size(1) != 3) {
        throw ShapeError("supervisor/seflow: window " + std::to_string(s) + ": flow " + c10::str(f.sizes()) + " for " +
                         std::to_string(win.points.size(0)) + " points");
      }
      const WindowFrame* next = nullptr;
      for (const WindowFrame& fr : win.frames)
        if (fr.offset == 1) next = &fr;
      if (next == nullptr) throw ShapeError("supervisor/seflow: window " + std::to_string(s) + " has no frame t+1");
      const torch::Tensor p = win.points.to(f.scalar_type()), q = next->points.to(f.scalar_type());
      const torch::Tensor dyn = DynamicClusterMask(win), dyn_q = FrameDynamicMask(*next);
      if (p.size(0) > 0 && q.size(0) > 0) chamfer = chamfer + ZeroIfNan(TruncatedChamfer(p + f, q, options_.truncate()).loss);
      const torch::Tensor still = ~dyn;
      if (still.any().item<bool>()) static_flow = static_flow + f.index({still}).norm(2, 1).mean();
      if (dyn.sum().item<int64_t>() <= options_.min_dynamic_points() || dyn_q.sum().item<int64_t>() <= options_.min_dynamic_points()) continue;
      ++qualifying;
      dynamic_chamfer = dynamic_chamfer + ZeroIfNan(TruncatedChamfer((p + f).index({dyn}), q.index({dyn_q}), options_.truncate()).loss);
      // Moved-cluster targets from the NN of p (without flow) in frame t+1.
      const KnnResult nn = NearestNeighbors(p.detach().to(torch::kFloat32), q.to(torch::kFloat32), 1);
      const torch::Tensor d = nn.dist2.squeeze(1), idx = nn.index.squeeze(1);
      fallback.push_back(d.index({d <= options_.truncate()}).to(f.scalar_type()));
      const torch::Tensor cluster = win.cluster.to(torch::kInt64);
      const torch::Tensor ids = std::get<0>(at::_unique(cluster.index({dyn}), /*sorted=*/true));
      for (int64_t k = 0; k < ids.size(0); ++k) {
        const torch::Tensor members = ((cluster == ids[k]) & dyn).nonzero().squeeze(1);
        const torch::Tensor nn_of = idx.index_select(0, members);
        const torch::Tensor target = MovedClusterTarget(d.index_select(0, members), dyn_q.index_select(0, nn_of),
                                                        q.index_select(0, nn_of) - p.detach().index_select(0, members));
        if (!target.defined()) continue;
        cluster_errors.push_back((f.index_select(0, members) - target).norm(2, 1));
      }
    }
    torch::Tensor moved = torch::zeros({}, options);
    if (!cluster_errors.empty()) {
      moved = torch::cat(cluster_errors).mean();
    } else if (qualifying > 0) {
      const torch::Tensor all = torch::cat(fallback);
      if (all.numel() > 0) moved = all.mean().detach();
    }
    const double windows = static_cast<double>(std::max<std::size_t>(1, batch.size()));
    const auto& w = options_.weights();
    return {{"chamfer", chamfer / windows, w.chamfer()},
            {"dynamic_chamfer", qualifying > 0 ? dynamic_chamfer / static_cast<double>(qualifying) : dynamic_chamfer, w.dynamic_chamfer()},
            {"static_flow", static_flow, w.static_flow()},
            {"dynamic_cluster", moved, w.dynamic_cluster()}};
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::SeflowLoss, teflow::Supervisor, "seflow",
              "SeFlow two-frame self-supervision: chamfer, dynamic chamfer, static and moved-cluster terms");
