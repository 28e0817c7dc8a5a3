#include "teflow/losses/seflow_terms.hpp"

#include <torch/torch.h>

#include <string>

#include "teflow/core/error.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/device_nearest.hpp"
#include "teflow/losses/moved_cluster_target.hpp"
#include "teflow/losses/window_labels.hpp"

namespace teflow {

torch::Tensor StaticFlowTerm(const torch::Tensor& f, const torch::Tensor& dyn) {
  const torch::Tensor still = ~dyn;
  if (!still.any().item<bool>()) return torch::zeros({}, f.options());
  return f.index({still}).norm(2, 1).mean();
}

bool QualifiesForDynamicTerms(const torch::Tensor& dyn,
                              const torch::Tensor& dyn_target,
                              int64_t min_points) {
  return dyn.sum().item<int64_t>() > min_points && dyn_target.sum().item<int64_t>() > min_points;
}

void MovedClusterTerm::Add(std::size_t window_index,
                           const Window& window,
                           const WindowFrame& next,
                           const torch::Tensor& p,
                           const torch::Tensor& f,
                           const torch::Tensor& dyn) {
  ++qualifying_;
  const torch::Tensor q = next.points.to(f.scalar_type());
  const torch::Tensor dyn_q = FrameDynamicMask(next);
  const KnnResult nn = NearestOnDevice(p.detach(), next.points, 1);  // on the tensors' device
  const torch::Tensor d = nn.dist2.squeeze(1), idx = nn.index.squeeze(1);
  fallback_.push_back(d.index({d <= truncate_}).to(f.scalar_type()));
  const torch::Tensor cluster = window.cluster.to(torch::kInt64);
  const torch::Tensor ids = std::get<0>(at::_unique(cluster.index({dyn}), /*sorted=*/true));
  for (int64_t k = 0; k < ids.size(0); ++k) {
    const torch::Tensor members = ((cluster == ids[k]) & dyn).nonzero().squeeze(1);
    const torch::Tensor nn_of = idx.index_select(0, members);
    const torch::Tensor target =
        MovedClusterTarget(d.index_select(0, members),
                           dyn_q.index_select(0, nn_of),
                           q.index_select(0, nn_of) - p.detach().index_select(0, members));
    torch::Tensor error;
    if (target.defined()) {
      error = (f.index_select(0, members) - target).norm(2, 1);
      errors_.push_back(error);
    }
    if (inspect_ == nullptr) continue;
    ClusterSupervision c;
    c.window = window_index;
    c.cluster = ids[k].item<int64_t>();
    c.points = members.size(0);
    const torch::Tensor mean = f.detach().index_select(0, members).mean(0).to(torch::kFloat64);
    for (int a = 0; a < 3; ++a)
      c.mean_prediction[static_cast<std::size_t>(a)] = mean[a].item<double>();
    if (!target.defined()) {
      c.note = "no target: no point of the cluster has a dynamic nearest neighbour in t+1";
    } else {
      SupervisionCandidate only;
      const torch::Tensor v = target.to(torch::kFloat64);
      for (int a = 0; a < 3; ++a)
        c.target[static_cast<std::size_t>(a)] = only.flow[static_cast<std::size_t>(a)] =
            v[a].item<double>();
      only.source = next.offset;
      only.score = 1.0;
      only.agrees_with_winner = true;
      c.candidates = {only};
      c.winner = 0;
      c.mean_error = error.detach().mean().item<double>();
      c.note =
          "SeFlow: the displacement to t+1 of the farthest-moving point whose neighbour is dynamic";
    }
    inspect_->push_back(c);
  }
}

torch::Tensor MovedClusterTerm::Loss(const torch::TensorOptions& options) const {
  if (!errors_.empty()) return torch::cat(errors_).mean();
  if (qualifying_ > 0) {
    const torch::Tensor all = torch::cat(fallback_);
    if (all.numel() > 0) return all.mean().detach().to(options.dtype());
  }
  return torch::zeros({}, options);
}

const WindowFrame* FrameAt(const Window& window, int offset) {
  for (const WindowFrame& frame : window.frames)
    if (frame.offset == offset) return &frame;
  return nullptr;
}

SeflowWindowTerms SeflowTermsOfWindow(const char* owner,
                                      std::size_t window_index,
                                      const Window& window,
                                      const torch::Tensor& f,
                                      double truncate,
                                      int64_t min_dynamic_points,
                                      MovedClusterTerm& moved) {
  const WindowFrame* next = FrameAt(window, +1);
  if (next == nullptr)
    throw ShapeError(std::string(owner) + ": window " + std::to_string(window_index) +
                     " has no frame t+1");
  const torch::Tensor p = window.points.to(f.scalar_type()), q = next->points.to(f.scalar_type());
  const torch::Tensor dyn = DynamicClusterMask(window), dyn_q = FrameDynamicMask(*next);
  SeflowWindowTerms out;
  out.chamfer = p.size(0) > 0 && q.size(0) > 0
                    ? ZeroIfNan(TruncatedChamfer(p + f, q, truncate).loss)
                    : torch::zeros({}, f.options());
  out.static_flow = StaticFlowTerm(f, dyn);
  out.qualifies = QualifiesForDynamicTerms(dyn, dyn_q, min_dynamic_points);
  if (!out.qualifies) {
    out.dynamic_chamfer = torch::zeros({}, f.options());
    return out;
  }
  out.dynamic_chamfer =
      ZeroIfNan(TruncatedChamfer((p + f).index({dyn}), q.index({dyn_q}), truncate).loss);
  moved.Add(window_index, window, *next, p, f, dyn);
  return out;
}

}  // namespace teflow
