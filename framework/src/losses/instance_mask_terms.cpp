#include "teflow/losses/instance_mask_terms.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"
#include "teflow/geometry/ball_query.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/losses/window_labels.hpp"

namespace teflow {
namespace {

void RequireMasks(const torch::Tensor& masks, int64_t n, const char* term) {
  if (masks.dim() != 2 || masks.size(0) != n || masks.size(1) < 1) {
    throw ShapeError(std::string(term) + ": masks " + c10::str(masks.sizes()) + " for " +
                     std::to_string(n) + " points; expected [" + std::to_string(n) + ", K]");
  }
}

// Σ_p w_p ‖M_{a_p} − M_{b_p}‖₁ over pairs (a_p, b_p) of rows of M [n, K] float32 CPU, without
// the [P, K] gather: forward one pass over the pairs, backward d M_a += g w_p sign(M_a − M_b),
// d M_b −= the same, into one buffer per worker thread summed at the end (the b side scatters).
class PairL1Function : public torch::autograd::Function<PairL1Function> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& masks_in,
                               const torch::Tensor& a,
                               const torch::Tensor& b,
                               const torch::Tensor& w) {
    const torch::Tensor m = masks_in.contiguous();
    const int64_t k = m.size(1), pairs = a.size(0);
    const float* md = m.data_ptr<float>();
    const int64_t *ad = a.data_ptr<int64_t>(), *bd = b.data_ptr<int64_t>();
    const float* wd = w.data_ptr<float>();
    const int workers = WorkerCount(0);
    std::vector<double> partial(static_cast<std::size_t>(workers), 0.0);
    ParallelBlocks(pairs, workers, 4096, [&](int worker, int64_t begin, int64_t end) {
      double sum = 0;
      for (int64_t p = begin; p < end; ++p) {
        const float *x = md + ad[p] * k, *y = md + bd[p] * k;
        float l1 = 0;
#pragma omp simd reduction(+ : l1)
        for (int64_t c = 0; c < k; ++c) l1 += std::abs(x[c] - y[c]);
        sum += static_cast<double>(wd[p]) * l1;
      }
      partial[static_cast<std::size_t>(worker)] += sum;
    });
    double total = 0;
    for (double v : partial) total += v;
    ctx->save_for_backward({m, a, b, w});
    return torch::full({}, total, m.options());
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &m = saved[0], &a = saved[1], &b = saved[2], &w = saved[3];
    const int64_t n = m.size(0), k = m.size(1), pairs = a.size(0);
    const float g = grad_outputs[0].item<float>();
    const int workers = WorkerCount(0);
    torch::Tensor buffers = torch::zeros({workers, n, k}, m.options());
    const float* md = m.data_ptr<float>();
    const int64_t *ad = a.data_ptr<int64_t>(), *bd = b.data_ptr<int64_t>();
    const float* wd = w.data_ptr<float>();
    float* gd = buffers.data_ptr<float>();
    ParallelBlocks(pairs, workers, 4096, [&](int worker, int64_t begin, int64_t end) {
      float* out = gd + static_cast<int64_t>(worker) * n * k;
      for (int64_t p = begin; p < end; ++p) {
        const float *x = md + ad[p] * k, *y = md + bd[p] * k;
        float *gx = out + ad[p] * k, *gy = out + bd[p] * k;
        const float scale = g * wd[p];
#pragma omp simd  // a_p != b_p (AppendPairs leaves a row's own index out): gx and gy do not overlap
        for (int64_t c = 0; c < k; ++c) {
          const float d = x[c] - y[c];
          const float s = d > 0 ? scale : (d < 0 ? -scale : 0.0f);
          gx[c] += s;
          gy[c] -= s;
        }
      }
    });
    return {buffers.sum(0), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

// The pairs (i, idx[i, c]) of a neighbour table [n, c] int64 as (a, b, weight) lists with weight
// `scale` per entry: entries equal to their row's own index are left out (their L1 and its
// gradient are exactly 0) and repeated entries of a row merged into one pair of summed weight.
void AppendPairs(const torch::Tensor& idx,
                 float scale,
                 std::vector<int64_t>& a,
                 std::vector<int64_t>& b,
                 std::vector<float>& w) {
  const torch::Tensor t = idx.contiguous();
  const int64_t n = t.size(0), c = t.size(1);
  const int64_t* d = t.data_ptr<int64_t>();
  std::vector<int64_t> row;
  for (int64_t i = 0; i < n; ++i) {
    row.assign(d + i * c, d + (i + 1) * c);
    std::sort(row.begin(), row.end());
    for (std::size_t s = 0; s < row.size();) {
      std::size_t e = s;
      while (e < row.size() && row[e] == row[s]) ++e;
      if (row[s] != i && row[s] >= 0) {
        a.push_back(i);
        b.push_back(row[s]);
        w.push_back(scale * static_cast<float>(e - s));
      }
      s = e;
    }
  }
}

}  // namespace

torch::Tensor InstanceSlotLabels(const Window& window, int64_t slots) {
  const int64_t n = window.points.size(0);
  if (!window.cluster.defined()) return torch::zeros({n}, torch::kInt64);
  torch::Tensor labels = torch::where(DynamicClusterMask(window),
                                      window.cluster.to(torch::kInt64),
                                      torch::zeros({n}, torch::kInt64));
  return labels.masked_fill(labels >= slots, 0);
}

std::pair<torch::Tensor, torch::Tensor> WeightedKabsch(const torch::Tensor& p,
                                                       const torch::Tensor& q,
                                                       const torch::Tensor& weights) {
  torch::NoGradGuard no_grad;
  const torch::Tensor pd = p.detach().to(torch::kFloat64), qd = q.detach().to(torch::kFloat64);
  const torch::Tensor w = weights.detach().to(torch::kFloat64);  // [N, K]
  const int64_t k = w.size(1);
  const torch::Tensor sw = w.sum(0);  // [K]
  const torch::Tensor valid = sw > 0;
  const torch::Tensor denom = torch::where(valid, sw, torch::ones_like(sw)).unsqueeze(1);
  const torch::Tensor pm = w.t().mm(pd) / denom, qm = w.t().mm(qd) / denom;  // [K, 3]
  // S_k = Σ_i w_ik p_i q_iᵀ − sw_k p̄_k q̄_kᵀ = Σ_i w_ik (p_i − p̄_k)(q_i − q̄_k)ᵀ, the first sum as
  // one product wᵀ [K, N] · (p_i q_iᵀ) [N, 9].
  const torch::Tensor outer = (pd.unsqueeze(2) * qd.unsqueeze(1)).view({pd.size(0), 9});
  const torch::Tensor s = w.t().mm(outer).view({k, 3, 3}) -
                          sw.view({k, 1, 1}) * pm.unsqueeze(2).matmul(qm.unsqueeze(1));
  auto [u, sigma, vh] = torch::linalg_svd(s, /*full_matrices=*/false);
  const torch::Tensor v = vh.transpose(1, 2);
  const torch::Tensor det = torch::linalg_det(v.matmul(u.transpose(1, 2)));
  torch::Tensor diag = torch::ones({k, 3}, torch::kFloat64);
  diag.select(1, 2).copy_(torch::sign(det).masked_fill(det == 0, 1.0));
  torch::Tensor r = v.matmul(torch::diag_embed(diag)).matmul(u.transpose(1, 2));
  torch::Tensor t = qm - r.matmul(pm.unsqueeze(2)).squeeze(2);
  const torch::Tensor eye = torch::eye(3, torch::kFloat64).expand({k, 3, 3});
  r = torch::where(valid.view({k, 1, 1}), r, eye);
  t = torch::where(valid.view({k, 1}), t, torch::zeros_like(t));
  return {r, t};
}

torch::Tensor RigidMaskTerm(const torch::Tensor& p,
                            const torch::Tensor& f,
                            const torch::Tensor& masks) {
  const int64_t n = p.size(0);
  RequireMasks(masks, n, "rigid term");
  if (n == 0) return torch::zeros({}, f.options());
  const torch::Tensor target = p + f;
  const auto [r, t] = WeightedKabsch(p, target, masks);
  // Σ_k M_ik (R_k p_i + t_k) = (Σ_k M_ik R_k) p_i + Σ_k M_ik t_k, with R and t constants.
  const torch::Tensor rs = r.to(masks.scalar_type()).view({-1, 9}), ts = t.to(masks.scalar_type());
  // (LibTorch's CPU bmm of N 3 × 3 products is one small GEMM call each: an elementwise product
  // and a sum instead.)
  const torch::Tensor blend =
      (masks.mm(rs).view({n, 3, 3}) * p.detach().unsqueeze(1)).sum(2) + masks.mm(ts);
  return (blend - target).norm(2, 1).mean();
}

torch::Tensor EvenlySpacedRows(int64_t n, int64_t count) {
  if (n <= count) return torch::arange(n, torch::kInt64);
  return torch::floor(torch::arange(count, torch::kFloat64) * (static_cast<double>(n) / count))
      .to(torch::kInt64);
}

torch::Tensor MaskSmoothnessTerm(const torch::Tensor& p,
                                 const torch::Tensor& masks,
                                 const MaskSmoothnessOptions& o) {
  const int64_t n = p.size(0);
  RequireMasks(masks, n, "smoothness term");
  if (n == 0) return torch::zeros({}, masks.options());
  const torch::Tensor rows = EvenlySpacedRows(n, o.max_points);
  const torch::Tensor ps = p.detach().index_select(0, rows).cpu().to(torch::kFloat32).contiguous();
  const torch::Tensor ms = masks.index_select(0, rows.to(masks.device()));
  const int64_t m = ps.size(0);
  const KnnResult knn = NearestNeighbors(ps, ps, static_cast<int>(std::min(o.knn, m)));
  const torch::Tensor too_far = knn.dist2 > o.knn_radius * o.knn_radius;
  const torch::Tensor knn_idx =
      torch::where(too_far, knn.index.select(1, 0).unsqueeze(1).expand_as(knn.index), knn.index);
  const torch::Tensor ball_idx = BallQuery(ps, ps, o.ball_radius, o.ball);
  // knn_weight · mean_i mean_c ‖M_i − M_{knn[i, c]}‖₁ + ball_weight · (the same over the ball).
  std::vector<int64_t> a, b;
  std::vector<float> w;
  AppendPairs(knn_idx, static_cast<float>(o.knn_weight / (m * knn_idx.size(1))), a, b, w);
  AppendPairs(ball_idx, static_cast<float>(o.ball_weight / (m * o.ball)), a, b, w);
  if (a.empty()) return (ms * 0).sum();  // every neighbour is the point itself: 0, connected
  const auto count = static_cast<int64_t>(a.size());
  const torch::Tensor at = torch::from_blob(a.data(), {count}, torch::kInt64).clone();
  const torch::Tensor bt = torch::from_blob(b.data(), {count}, torch::kInt64).clone();
  const torch::Tensor wt = torch::from_blob(w.data(), {count}, torch::kFloat32).clone();
  return PairL1Function::apply(ms.cpu().to(torch::kFloat32), at, bt, wt)
      .to(masks.device(), masks.scalar_type());
}

torch::Tensor MaskFocalTerm(const torch::Tensor& masks, const torch::Tensor& labels) {
  RequireMasks(masks, labels.size(0), "mask focal term");
  if (masks.size(0) == 0) return torch::zeros({}, masks.options());
  const torch::Tensor ce =
      -torch::log_softmax(masks, 1).gather(1, labels.to(masks.device()).unsqueeze(1)).squeeze(1);
  const torch::Tensor pt = torch::exp(-ce);
  return ((1 - pt).pow(2) * ce).mean();
}

torch::Tensor BackgroundFocalTerm(const torch::Tensor& masks, const torch::Tensor& labels) {
  RequireMasks(masks, labels.size(0), "background focal term");
  if (masks.size(0) == 0) return torch::zeros({}, masks.options());
  const torch::Tensor b = torch::softmax(masks, 1).select(1, 0);
  const torch::Tensor y = (labels.to(masks.device()) != 0).to(masks.scalar_type());
  const torch::Tensor bce = -(1 - y) * torch::clamp_min(torch::log(b), -100) -
                            y * torch::clamp_min(torch::log1p(-b), -100);
  const torch::Tensor pt = torch::exp(-bce);
  return ((1 - pt).pow(2) * bce).mean();
}

torch::Tensor ForegroundConsistencyTerm(const torch::Tensor& p,
                                        const torch::Tensor& masks,
                                        int64_t max_points,
                                        double distance,
                                        double min_loss) {
  RequireMasks(masks, p.size(0), "foreground consistency term");
  const torch::Tensor constant = torch::full({}, min_loss, masks.options());
  if (p.size(0) == 0) return constant;
  const torch::Tensor fg = torch::nonzero(masks.detach().argmax(1) != 0).squeeze(1);
  if (fg.numel() == 0) return constant;
  const torch::Tensor rows =
      fg.index_select(0, EvenlySpacedRows(fg.numel(), max_points).to(fg.device()));
  const torch::Tensor pts = p.detach().index_select(0, rows).to(torch::kFloat64);
  const torch::Tensor m = masks.index_select(0, rows);
  const torch::Tensor far = torch::cdist(pts, pts) > distance;  // [F, F]; the diagonal is 0
  if (!far.any().item<bool>()) return constant;
  const torch::Tensor norms = m.norm(2, 1);
  const torch::Tensor cos =
      m.mm(m.t()) / torch::clamp_min(norms.unsqueeze(1) * norms.unsqueeze(0), 1e-8);
  return torch::clamp_min(cos.masked_select(far.to(cos.device())), 0).mean();
}

}  // namespace teflow
