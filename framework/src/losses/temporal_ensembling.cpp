#include "teflow/losses/temporal_ensembling.hpp"

#include <algorithm>
#include <cmath>

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

ClusterTarget EnsembleClusterTarget(const torch::Tensor& predicted, const std::vector<FrameEvidence>& evidence,
                                    const EnsembleOptions& o) {
  if (!predicted.defined() || predicted.dim() != 2 || predicted.size(1) != 3 || predicted.size(0) == 0) {
    throw ShapeError("EnsembleClusterTarget: predicted must be [|C| > 0, 3]");
  }
  const int64_t n = predicted.size(0);
  const bool use_external = o.candidate_pool() != "internal", use_internal = o.candidate_pool() != "external";
  std::vector<torch::Tensor> candidates, distances;
  std::vector<int64_t> offsets;
  if (use_external) {
    for (const FrameEvidence& e : evidence) {
      if (!e.displacement.defined() || e.displacement.size(0) == 0 || e.offset == 0) continue;
      if (e.displacement.size(0) != n) throw ShapeError("EnsembleClusterTarget: evidence has one row per cluster point");
      if (o.small_clusters() == "skip" && n <= o.top_k()) continue;
      const torch::Tensor d = e.displacement.detach().to(predicted.scalar_type());
      const torch::Tensor mag2 = d.pow(2).sum(1);
      const int64_t k = std::min<int64_t>(o.top_k(), n);
      const torch::Tensor top = std::get<1>(mag2.topk(k, 0, /*largest=*/true, /*sorted=*/true));
      candidates.push_back(d.index_select(0, top) / static_cast<double>(e.offset));  // per-frame forward flow
      distances.push_back(mag2.index_select(0, top));
      offsets.insert(offsets.end(), static_cast<std::size_t>(k), e.offset);
    }
  }
  ClusterTarget out;
  if (use_internal) {
    const torch::Tensor internal = predicted.mean(0, true);
    candidates.push_back(internal);
    distances.push_back(internal.norm(2, 1));  // the reference mixes this unsquared norm in
    offsets.push_back(0);
  }
  if (candidates.empty()) return out;
  const torch::Tensor pool = torch::cat(candidates);  // [P, 3]
  const int64_t p = pool.size(0);
  out.candidates = pool;
  out.offsets = torch::tensor(offsets, torch::kInt64);
  std::vector<double> decay_values(static_cast<std::size_t>(p));
  for (int64_t i = 0; i < p; ++i) decay_values[static_cast<std::size_t>(i)] = std::pow(o.time_decay(), std::abs(static_cast<double>(offsets[i])));
  const torch::Tensor decay = torch::tensor(decay_values, torch::kFloat64).to(pool.scalar_type());
  torch::Tensor w;
  if (!o.reliability()) {
    w = torch::ones({p}, pool.options().requires_grad(false));
  } else if (o.weight_formula() == "paper") {
    w = decay * (1.0 + pool.pow(2).sum(1));
  } else {
    const torch::Tensor dist = torch::cat(distances);
    w = decay * (1.0 + (dist - dist.min()) / (dist.max() - dist.min() + 1e-6));
  }
  torch::Tensor agree;  // [P, P] float 0/1
  if (o.consensus()) {
    const torch::Tensor f = pool.detach();
    const torch::Tensor norm = f.norm(2, 1);
    const torch::Tensor nonzero = norm > 0;
    const torch::Tensor cos = f.matmul(f.t()) / (norm.unsqueeze(1) * norm.unsqueeze(0)).clamp_min(1e-12);
    agree = ((cos > o.cos_threshold()) & nonzero.unsqueeze(1) & nonzero.unsqueeze(0)).to(pool.scalar_type());
  } else {
    agree = torch::ones({p, p}, pool.options().requires_grad(false));
  }
  const torch::Tensor scores = agree.matmul(w.detach());
  out.weights = w;
  out.scores = scores;
  const torch::Tensor score_values = scores.to(torch::kFloat64);
  const auto s = score_values.accessor<double, 1>();
  int64_t best = 0;
  for (int64_t i = 1; i < p; ++i)
    if (s[i] > s[best]) best = i;  // the first maximum
  out.winner = best;
  out.agreeing = agree[best] > 0;
  if (o.aggregation()) {
    const torch::Tensor sel = agree[best] * w;
    const torch::Tensor den = sel.sum();
    out.target = den.item<double>() > 1e-6 ? (sel.unsqueeze(1) * pool).sum(0) / den : pool[best];
  } else {
    out.target = pool[best];
  }
  return out;
}

}  // namespace teflow
