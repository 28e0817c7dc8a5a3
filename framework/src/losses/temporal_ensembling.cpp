#include "teflow/losses/temporal_ensembling.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Candidate {
  std::array<double, 3> f{};
  int offset = 0;  // 0 = internal
  double distance =
      0.0;  // the reference formula's D: squared NN distance, ‖f̂_C‖ for the internal one
};

enum class Mode { kNone, kAverage, kInternal, kConstant };

// The vote of one cluster, on values; plus what the batched target formula needs.
struct Vote {
  std::vector<Candidate> pool;
  bool internal = false;  // the last candidate is the internal one
  std::vector<double> weight, score;
  std::vector<char> agrees;  // with the winner
  int64_t winner = -1;
  Mode mode = Mode::kNone;
  std::array<double, 3> constant{};  // kConstant: the winning external candidate
  // kAverage, over the external candidates that agree with the winner: paper / unit weights
  // A = Σ w f, a = Σ w; reference A = Σ γ^m f, B = Σ γ^m D f, a = Σ γ^m, b = Σ γ^m D.
  std::array<double, 3> A{}, B{};
  double a = 0.0, b = 0.0;
  double internal_agrees = 0.0;
  double ext_min = kInf, ext_max = -kInf;  // over the external candidates' D
};

double Norm2(const std::array<double, 3>& v) { return v[0] * v[0] + v[1] * v[1] + v[2] * v[2]; }

// T: the element type of the displacement rows (float32 in training, float64 in gradient checks).
template <class T>
Vote CastVote(int64_t begin,
              int64_t end,
              const std::vector<const T*>& displacement,
              const std::vector<int>& offsets,
              const double* mean,
              const EnsembleOptions& o) {
  Vote v;
  const int64_t n = end - begin;
  const bool use_external = o.candidate_pool() != CandidatePool::kInternal,
             use_internal = o.candidate_pool() != CandidatePool::kExternal;
  const double gamma = o.time_decay();
  if (use_external && !(o.small_clusters() == SmallClusters::kSkip && n <= o.top_k())) {
    const int64_t k = std::min<int64_t>(o.top_k(), n);
    std::vector<int64_t> rows;
    rows.reserve(static_cast<std::size_t>(n));
    std::vector<double> mag2(static_cast<std::size_t>(n));
    for (std::size_t f = 0; f < displacement.size(); ++f) {
      const T* d = displacement[f];
      if (d == nullptr || offsets[f] == 0) continue;
      int64_t matched = 0;  // rows with a finite displacement (a row without a match is NaN)
      rows.clear();
      for (int64_t i = 0; i < n; ++i) {
        const T* r = d + (begin + i) * 3;
        const double x = r[0], y = r[1], z = r[2];
        mag2[static_cast<std::size_t>(i)] = x * x + y * y + z * z;
        if (std::isfinite(mag2[static_cast<std::size_t>(i)])) {
          rows.push_back(i);
          ++matched;
        }
      }
      const int64_t k_here = std::min<int64_t>(k, matched);
      std::partial_sort(rows.begin(), rows.begin() + k_here, rows.end(), [&](int64_t x, int64_t y) {
        const double mx = mag2[static_cast<std::size_t>(x)], my = mag2[static_cast<std::size_t>(y)];
        return mx > my || (mx == my && x < y);
      });
      for (int64_t j = 0; j < k_here; ++j) {
        const int64_t i = rows[static_cast<std::size_t>(j)];
        const T* r = d + (begin + i) * 3;
        Candidate c;
        for (int a = 0; a < 3; ++a)
          c.f[static_cast<std::size_t>(a)] =
              static_cast<double>(r[a]) / offsets[f];  // per-frame forward flow
        c.offset = offsets[f];
        c.distance = mag2[static_cast<std::size_t>(i)];
        v.ext_min = std::min(v.ext_min, c.distance);
        v.ext_max = std::max(v.ext_max, c.distance);
        v.pool.push_back(c);
      }
    }
  }
  if (use_internal) {
    Candidate c;
    for (int a = 0; a < 3; ++a) c.f[static_cast<std::size_t>(a)] = mean[a];
    c.distance = std::sqrt(Norm2(c.f));  // the reference mixes this unsquared norm in
    v.pool.push_back(c);
    v.internal = true;
  }
  const std::size_t p = v.pool.size();
  if (p == 0) return v;
  // Reliability weights.
  v.weight.assign(p, 1.0);
  double lo = kInf, hi = -kInf;
  for (const Candidate& c : v.pool) {
    lo = std::min(lo, c.distance);
    hi = std::max(hi, c.distance);
  }
  if (o.reliability()) {
    for (std::size_t i = 0; i < p; ++i) {
      const Candidate& c = v.pool[i];
      const double decay = std::pow(gamma, std::abs(static_cast<double>(c.offset)));
      v.weight[i] = o.weight_formula() == WeightFormula::kPaper
                        ? decay * (1.0 + Norm2(c.f))
                        : decay * (1.0 + (c.distance - lo) / (hi - lo + 1e-6));
    }
  }
  // Directional consensus and votes.
  std::vector<double> norm(p);
  for (std::size_t i = 0; i < p; ++i) norm[i] = std::sqrt(Norm2(v.pool[i].f));
  const auto agree = [&](std::size_t x, std::size_t y) {
    if (!o.consensus()) return true;
    if (!(norm[x] > 0) || !(norm[y] > 0)) return false;  // zero vectors agree with nothing
    const auto& fx = v.pool[x].f;
    const auto& fy = v.pool[y].f;
    const double dot = fx[0] * fy[0] + fx[1] * fy[1] + fx[2] * fy[2];
    return dot / std::max(norm[x] * norm[y], 1e-12) > o.cos_threshold();
  };
  v.score.assign(p, 0.0);
  for (std::size_t x = 0; x < p; ++x)
    for (std::size_t y = 0; y < p; ++y)
      if (agree(x, y)) v.score[x] += v.weight[y];
  std::size_t best = 0;
  for (std::size_t i = 1; i < p; ++i)
    if (v.score[i] > v.score[best]) best = i;  // the first maximum
  v.winner = static_cast<int64_t>(best);
  v.agrees.assign(p, 0);
  double den = 0.0;
  for (std::size_t y = 0; y < p; ++y) {
    v.agrees[y] = agree(best, y) ? 1 : 0;
    if (v.agrees[y]) den += v.weight[y];
  }
  const bool best_internal = v.internal && best + 1 == p;
  if (o.aggregation() && den > 1e-6) {
    v.mode = Mode::kAverage;
    const bool reference = o.reliability() && o.weight_formula() == WeightFormula::kReference;
    for (std::size_t y = 0; y < p; ++y) {
      if (!v.agrees[y]) continue;
      if (v.internal && y + 1 == p) {
        v.internal_agrees = 1.0;
        continue;
      }
      const Candidate& c = v.pool[y];
      const double g =
          reference ? std::pow(gamma, std::abs(static_cast<double>(c.offset))) : v.weight[y];
      for (int a = 0; a < 3; ++a) {
        v.A[static_cast<std::size_t>(a)] += g * c.f[static_cast<std::size_t>(a)];
        if (reference)
          v.B[static_cast<std::size_t>(a)] += g * c.distance * c.f[static_cast<std::size_t>(a)];
      }
      v.a += g;
      if (reference) v.b += g * c.distance;
    }
  } else if (best_internal) {
    v.mode = Mode::kInternal;
  } else {
    v.mode = Mode::kConstant;
    v.constant = v.pool[best].f;
  }
  return v;
}

torch::Tensor FromValues(const std::vector<double>& values,
                         std::vector<int64_t> shape,
                         torch::ScalarType dtype) {
  return torch::from_blob(const_cast<double*>(values.data()), shape, torch::kFloat64)
      .to(dtype, /*non_blocking=*/false, /*copy=*/true);
}

}  // namespace

EnsembleTargets EnsembleClusterTargets(const torch::Tensor& means,
                                       const ClusterEvidence& evidence,
                                       const EnsembleOptions& o,
                                       bool details) {
  const int64_t clusters = static_cast<int64_t>(evidence.start.size()) - 1;
  if (!means.defined() || means.dim() != 2 || means.size(1) != 3 || clusters < 0 ||
      means.size(0) != clusters) {
    throw ShapeError("EnsembleClusterTargets: means must be [C, 3] with C + 1 cluster offsets");
  }
  if (evidence.offsets.size() != evidence.displacement.size()) {
    throw ShapeError("EnsembleClusterTargets: one offset per frame's displacement");
  }
  const int64_t rows = clusters > 0 ? evidence.start.back() : 0;
  // The vote reads the rows in place when every frame is contiguous float32 (the loss's case), else
  // from float64 copies.
  bool float32 = true;
  for (const torch::Tensor& d : evidence.displacement) {
    if (!d.defined() || d.size(0) == 0) continue;
    if (d.dim() != 2 || d.size(0) != rows || d.size(1) != 3) {
      throw ShapeError("EnsembleClusterTargets: displacement " + c10::str(d.sizes()) + " for " +
                       std::to_string(rows) + " cluster rows");
    }
    float32 = float32 && d.scalar_type() == torch::kFloat32 && d.device().is_cpu();
  }
  std::vector<torch::Tensor> held;
  std::vector<const float*> rows32;
  std::vector<const double*> rows64;
  for (const torch::Tensor& d : evidence.displacement) {
    if (!d.defined() || d.size(0) == 0) {
      rows32.push_back(nullptr);
      rows64.push_back(nullptr);
      continue;
    }
    held.push_back(
        d.detach().to(torch::kCPU, float32 ? torch::kFloat32 : torch::kFloat64).contiguous());
    rows32.push_back(float32 ? held.back().data_ptr<float>() : nullptr);
    rows64.push_back(float32 ? nullptr : held.back().data_ptr<double>());
  }
  const torch::Tensor mean_values = means.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  const double* mv = mean_values.data_ptr<double>();
  std::vector<Vote> votes;
  votes.reserve(static_cast<std::size_t>(clusters));
  for (int64_t c = 0; c < clusters; ++c) {
    const int64_t begin = evidence.start[static_cast<std::size_t>(c)],
                  end = evidence.start[static_cast<std::size_t>(c) + 1];
    votes.push_back(float32 ? CastVote(begin, end, rows32, evidence.offsets, mv + c * 3, o)
                            : CastVote(begin, end, rows64, evidence.offsets, mv + c * 3, o));
  }
  // The batched, differentiable target (see the header): for kAverage clusters
  //   f̄ = (A + (B − lo·A)·s + q·w_int·m) / (a + (b − lo·a)·s + q·w_int),
  // q = 1 when the internal candidate agrees with the winner; the reference formula has
  // lo = min(ext_min, ‖m‖), hi = max(ext_max, ‖m‖), s = 1 / (hi − lo + 1e-6), w_int = 1 + (‖m‖ −
  // lo)·s; the paper's s = 0, w_int = 1 + ‖m‖²; without reliability w_int = 1.
  std::vector<double> A(static_cast<std::size_t>(clusters) * 3), B(A.size()), constant(A.size()),
      a(static_cast<std::size_t>(clusters)), b(a.size()), q(a.size()), ext_min(a.size()),
      ext_max(a.size()), average(a.size()), internal(a.size()), has(a.size()),
      has_internal(a.size());
  for (std::size_t c = 0; c < votes.size(); ++c) {
    const Vote& v = votes[c];
    for (std::size_t k = 0; k < 3; ++k) {
      A[c * 3 + k] = v.A[k];
      B[c * 3 + k] = v.B[k];
      constant[c * 3 + k] = v.constant[k];
    }
    a[c] = v.a;
    b[c] = v.b;
    q[c] = v.internal_agrees;
    ext_min[c] = v.ext_min;
    ext_max[c] = v.ext_max;
    average[c] = v.mode == Mode::kAverage ? 1.0 : 0.0;
    internal[c] = v.mode == Mode::kInternal ? 1.0 : 0.0;
    has[c] = v.mode == Mode::kNone ? 0.0 : 1.0;
    has_internal[c] = v.internal ? 1.0 : 0.0;
  }
  const auto dtype = means.scalar_type();
  const auto dev = means.device();
  const auto col = [&](const std::vector<double>& x) {
    return FromValues(x, {clusters}, dtype).to(dev);
  };
  const auto mat = [&](const std::vector<double>& x) {
    return FromValues(x, {clusters, 3}, dtype).to(dev);
  };
  const torch::Tensor m = means;
  torch::Tensor num = mat(A), den = col(a), w_int;
  if (!o.reliability()) {
    w_int = torch::ones({clusters}, m.options().requires_grad(false));
  } else if (o.weight_formula() == WeightFormula::kPaper) {
    w_int = 1.0 + m.pow(2).sum(1);
  } else {
    const torch::Tensor norm = m.norm(2, 1);
    const torch::Tensor with_internal = col(has_internal) > 0;
    const torch::Tensor emin = col(ext_min), emax = col(ext_max);
    const torch::Tensor lo = torch::where(with_internal, torch::minimum(emin, norm), emin);
    const torch::Tensor hi = torch::where(with_internal, torch::maximum(emax, norm), emax);
    const torch::Tensor used =
        col(average) > 0;  // elsewhere lo/hi may be ±inf: keep them out of the graph
    const torch::Tensor lo_safe = torch::where(used, lo, torch::zeros_like(lo));
    const torch::Tensor s = torch::where(used, 1.0 / (hi - lo + 1e-6), torch::zeros_like(lo));
    num = num + (mat(B) - lo_safe.unsqueeze(1) * num) * s.unsqueeze(1);
    den = den + (col(b) - lo_safe * den) * s;
    w_int = 1.0 + (norm - lo_safe) * s;
  }
  const torch::Tensor qw = col(q) * w_int;
  num = num + qw.unsqueeze(1) * m;
  den = den + qw;
  const torch::Tensor is_average = col(average) > 0;
  const torch::Tensor averaged =
      num / torch::where(is_average, den, torch::ones_like(den)).unsqueeze(1);
  EnsembleTargets out;
  out.targets = torch::where(is_average.unsqueeze(1),
                             averaged,
                             torch::where((col(internal) > 0).unsqueeze(1), m, mat(constant)));
  out.has_target = col(has) > 0;
  if (!details) return out;
  for (std::size_t c = 0; c < votes.size(); ++c) {
    const Vote& v = votes[c];
    ClusterTarget t;
    t.winner = v.winner;
    const int64_t p = static_cast<int64_t>(v.pool.size());
    std::vector<double> cand;
    std::vector<int64_t> offs;
    for (const Candidate& k : v.pool) {
      cand.insert(cand.end(), k.f.begin(), k.f.end());
      offs.push_back(k.offset);
    }
    t.candidates = FromValues(cand, {p, 3}, dtype);
    t.offsets = torch::tensor(offs, torch::kInt64);
    t.weights = FromValues(v.weight, {p}, dtype);
    t.scores = FromValues(v.score, {p}, dtype);
    std::vector<double> agrees(v.agrees.begin(), v.agrees.end());
    t.agreeing = FromValues(agrees, {p}, torch::kFloat64) > 0;
    if (v.mode != Mode::kNone) t.target = out.targets[static_cast<int64_t>(c)];
    out.details.push_back(std::move(t));
  }
  return out;
}

ClusterTarget EnsembleClusterTarget(const torch::Tensor& predicted,
                                    const std::vector<FrameEvidence>& evidence,
                                    const EnsembleOptions& o) {
  if (!predicted.defined() || predicted.dim() != 2 || predicted.size(1) != 3 ||
      predicted.size(0) == 0) {
    throw ShapeError("EnsembleClusterTarget: predicted must be [|C| > 0, 3]");
  }
  ClusterEvidence e;
  e.start = {0, predicted.size(0)};
  for (const FrameEvidence& f : evidence) {
    if (f.displacement.defined() && f.displacement.size(0) > 0 &&
        f.displacement.size(0) != predicted.size(0)) {
      throw ShapeError("EnsembleClusterTarget: evidence has one row per cluster point");
    }
    e.offsets.push_back(f.offset);
    e.displacement.push_back(f.displacement);
  }
  EnsembleTargets t = EnsembleClusterTargets(predicted.mean(0, true), e, o, /*details=*/true);
  return std::move(t.details.front());
}

}  // namespace teflow
