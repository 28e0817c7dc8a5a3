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

// The op's view of its inputs: masks [n, k], a neighbour table [n, columns], column weights.
struct NeighbourRows {
  const float* masks;
  const int64_t* table;
  const float* weights;
  int64_t k, columns;
};

// Calls visit(x, y, i, j, weight) for the pairs of rows [begin, end) of the table, x and y the
// mask rows of i and j: one pair per run of equal consecutive entries j of row i, with the run's
// summed column weight, leaving out entries equal to i (their L1 and its gradient are exactly 0)
// and the -1 of "no neighbour". The ball query's padding (its first neighbour repeated to the
// end) is one run, one pair.
template <class Visit>
__attribute__((always_inline)) inline void ForEachNeighbourPair(const NeighbourRows& r,
                                                                int64_t begin,
                                                                int64_t end,
                                                                Visit&& visit) {
  for (int64_t i = begin; i < end; ++i) {
    const int64_t* row = r.table + i * r.columns;
    for (int64_t s = 0; s < r.columns;) {
      float weight = 0;
      int64_t e = s;
      for (; e < r.columns && row[e] == row[s]; ++e) weight += r.weights[e];
      if (row[s] != i && row[s] >= 0)
        visit(r.masks + i * r.k, r.masks + row[s] * r.k, i, row[s], weight);
      s = e;
    }
  }
}

// The op's two loops, compiled for AVX-512, AVX2 and the baseline and chosen at load time (GCC's
// target_clones: the CPU's features, never -march): the L1 over the K slots and its sign
// accumulation run 16 or 8 wide there.
__attribute__((target_clones("avx512f", "avx2", "default"))) double NeighbourL1Rows(
    const NeighbourRows& r, int64_t begin, int64_t end) {
  double sum = 0;
  ForEachNeighbourPair(
      r,
      begin,
      end,
      [&](const float* x, const float* y, int64_t, int64_t, float w)
          __attribute__((always_inline)) {
            float l1 = 0;
#pragma omp simd reduction(+ : l1)
            for (int64_t c = 0; c < r.k; ++c) l1 += std::abs(x[c] - y[c]);
            sum += static_cast<double>(w) * l1;
          });
  return sum;
}

// grad [n, k] += g w sign(M_i − M_j) at row i and −= the same at row j, for the rows' pairs.
__attribute__((target_clones("avx512f", "avx2", "default"))) void NeighbourL1GradRows(
    const NeighbourRows& r, float g, float* grad, int64_t begin, int64_t end) {
  ForEachNeighbourPair(
      r,
      begin,
      end,
      [&](const float* x, const float* y, int64_t i, int64_t j, float w)
          __attribute__((always_inline)) {
            float *gx = grad + i * r.k, *gy = grad + j * r.k;
            const float scale = g * w;
#pragma omp simd  // j != i (ForEachNeighbourPair leaves a row's own index out): no overlap
            for (int64_t c = 0; c < r.k; ++c) {
              const float d = x[c] - y[c];
              const float s = d > 0 ? scale : (d < 0 ? -scale : 0.0f);
              gx[c] += s;
              gy[c] -= s;
            }
          });
}

// Σ_i Σ_c w_c ‖M_i − M_{idx[i, c]}‖₁ over a neighbour table idx [n, C] int64 of the rows of
// M [n, K] float32 CPU, with column weights w [C] float32, straight from the table: no pair list
// and no [n, C, K] gather. Forward one pass over the rows; backward d M_i += g w sign(M_i − M_j),
// d M_j −= the same, into one buffer per worker thread summed at the end (the j side scatters).
class NeighbourL1Function : public torch::autograd::Function<NeighbourL1Function> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& masks_in,
                               const torch::Tensor& table_in,
                               const torch::Tensor& weights_in) {
    const torch::Tensor m = masks_in.contiguous(), table = table_in.contiguous(),
                        w = weights_in.contiguous();
    const int64_t n = m.size(0), k = m.size(1), columns = table.size(1);
    const NeighbourRows rows{
        m.data_ptr<float>(), table.data_ptr<int64_t>(), w.data_ptr<float>(), k, columns};
    const int workers = WorkerCount(0);
    std::vector<double> partial(static_cast<std::size_t>(workers), 0.0);
    ParallelBlocks(n, workers, 256, [&](int worker, int64_t begin, int64_t end) {
      partial[static_cast<std::size_t>(worker)] += NeighbourL1Rows(rows, begin, end);
    });
    double total = 0;
    for (double v : partial) total += v;
    ctx->save_for_backward({m, table, w});
    return torch::full({}, total, m.options());
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &m = saved[0], &table = saved[1], &w = saved[2];
    const int64_t n = m.size(0), k = m.size(1), columns = table.size(1);
    const float g = grad_outputs[0].item<float>();
    const int workers = WorkerCount(0);
    torch::Tensor buffers = torch::zeros({workers, n, k}, m.options());
    const NeighbourRows rows{
        m.data_ptr<float>(), table.data_ptr<int64_t>(), w.data_ptr<float>(), k, columns};
    float* gd = buffers.data_ptr<float>();
    ParallelBlocks(n, workers, 256, [&](int worker, int64_t begin, int64_t end) {
      NeighbourL1GradRows(rows, g, gd + static_cast<int64_t>(worker) * n * k, begin, end);
    });
    return {workers == 1 ? buffers.squeeze(0) : buffers.sum(0), torch::Tensor(), torch::Tensor()};
  }
};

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
  // knn_weight · mean_i mean_c ‖M_i − M_{knn[i, c]}‖₁ + ball_weight · (the same over the ball),
  // the two tables side by side with their columns' weights.
  const int64_t kc = knn_idx.size(1), bc = ball_idx.size(1);
  const torch::Tensor table = torch::cat({knn_idx, ball_idx}, 1);
  const torch::Tensor weights =
      torch::cat({torch::full({kc}, o.knn_weight / static_cast<double>(m * kc), torch::kFloat32),
                  torch::full({bc}, o.ball_weight / static_cast<double>(m * bc), torch::kFloat32)});
  return NeighbourL1Function::apply(ms.cpu().to(torch::kFloat32), table, weights)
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
