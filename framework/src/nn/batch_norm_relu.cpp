// relu(batch_norm(x) + residual) in one autograd function (equations: batch_norm_relu.hpp).
// Rows are split into a fixed number of row ranges (the same for every call with the same N and
// thread count), so the float64 sums, and the results, do not depend on thread timing. The row
// loops work on 4 channels at a time in explicit 128-bit vectors (baseline x86-64) where C is a
// multiple of 4: left to the compiler, the loops over several same-shaped buffers stayed scalar
// and were slower than LibTorch's own batch norm (bench/RESULTS.md).
#include "batch_norm_relu.hpp"

#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>

namespace teflow::sparse {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

constexpr int64_t kRowBlock = 256;  // rows summed in float before adding into float64

typedef float F4 __attribute__((vector_size(16)));

// L channels at a time: L = 4 in a 128-bit vector, L = 1 a float.
template <int L>
struct Lanes;

template <>
struct Lanes<4> {
  using V = F4;
  static constexpr int64_t kWidth = 4;
  static V Load(const float* p) {
    V v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  static void Store(float* p, V v) { std::memcpy(p, &v, sizeof v); }
  static V Zero() { return V{0.0f, 0.0f, 0.0f, 0.0f}; }
  static V Relu(V v) { return v > Zero() ? v : Zero(); }
  static V Where(V keep_if_positive, V v) { return keep_if_positive > Zero() ? v : Zero(); }
};

template <>
struct Lanes<1> {
  using V = float;
  static constexpr int64_t kWidth = 1;
  static V Load(const float* p) { return *p; }
  static void Store(float* p, V v) { *p = v; }
  static V Zero() { return 0.0f; }
  static V Relu(V v) { return v > 0.0f ? v : 0.0f; }
  static V Where(V keep_if_positive, V v) { return keep_if_positive > 0.0f ? v : 0.0f; }
};

// f(lanes) with lanes = 4 where C is a multiple of 4, else 1 (std::integral_constant).
template <class F>
void WithLanes(int64_t c, F f) {
  if (c % 4 == 0) return f(std::integral_constant<int, 4>{});
  return f(std::integral_constant<int, 1>{});
}

// Row ranges of the reductions: enough for every thread, never tiny.
int64_t Ranges(int64_t rows, int64_t channels) {
  const int64_t by_size = std::max<int64_t>(1, rows * channels / 32768);
  return std::min<int64_t>(at::get_num_threads(), by_size);
}

// Σ over rows of a(row) and b(row) per channel, in float64: `add(row, fa, fb)` adds one row's
// terms into the float accumulators fa, fb [C]; blocks of kRowBlock rows are added in float, the
// blocks in float64, over a fixed split into row ranges (one per thread).
template <class RowTerms>
void ChannelSums(
    int64_t rows, int64_t c, RowTerms add, std::vector<double>& sa, std::vector<double>& sb) {
  const int64_t ranges = Ranges(rows, c);
  std::vector<double> partial(static_cast<std::size_t>(ranges * 2 * c), 0.0);
  at::parallel_for(0, ranges, 1, [&](int64_t g0, int64_t g1) {
    std::vector<float> acc(static_cast<std::size_t>(2 * c));
    for (int64_t g = g0; g < g1; ++g) {
      const int64_t first = g * rows / ranges, last = (g + 1) * rows / ranges;
      double* pa = partial.data() + g * 2 * c;
      double* pb = pa + c;
      for (int64_t r0 = first; r0 < last; r0 += kRowBlock) {
        std::fill(acc.begin(), acc.end(), 0.0f);
        const int64_t r1 = std::min(last, r0 + kRowBlock);
        for (int64_t row = r0; row < r1; ++row) add(row, acc.data(), acc.data() + c);
        for (int64_t j = 0; j < c; ++j) {
          pa[j] += acc[j];
          pb[j] += acc[c + j];
        }
      }
    }
  });
  sa.assign(static_cast<std::size_t>(c), 0.0);
  sb.assign(static_cast<std::size_t>(c), 0.0);
  for (int64_t g = 0; g < ranges; ++g)
    for (int64_t j = 0; j < c; ++j) {
      sa[j] += partial[g * 2 * c + j];
      sb[j] += partial[g * 2 * c + c + j];
    }
}

// Elementwise over row ranges of at least ~32k values.
template <class Rows>
void OverRows(int64_t rows, int64_t c, Rows f) {
  at::parallel_for(0, rows, std::max<int64_t>(1, 32768 / std::max<int64_t>(c, 1)), f);
}

// Per-channel mean and biased variance of x [N, C] in one pass over the rows: sums of d = x − s
// and d² with the shift s = the first row (shifted data keep the sums small where |μ| ≫ σ).
void MeanVariance(
    const float* x, int64_t n, int64_t c, std::vector<double>& mean, std::vector<double>& var) {
  std::vector<double> sum, sum_sq;
  WithLanes(c, [&](auto lanes) {
    constexpr int kL = decltype(lanes)::value;
    using Op = Lanes<kL>;
    ChannelSums(
        n,
        c,
        [&](int64_t row, float* s, float* q) {
          const float* xr = x + row * c;
          for (int64_t j = 0; j < c; j += kL) {
            const auto d = Op::Load(xr + j) - Op::Load(x + j);
            Op::Store(s + j, Op::Load(s + j) + d);
            Op::Store(q + j, Op::Load(q + j) + d * d);
          }
        },
        sum,
        sum_sq);
  });
  mean.resize(static_cast<std::size_t>(c));
  var.resize(static_cast<std::size_t>(c));
  const double count = static_cast<double>(n);
  for (int64_t j = 0; j < c; ++j) {
    const double shifted_mean = sum[j] / count;
    mean[j] = static_cast<double>(x[j]) + shifted_mean;
    var[j] = std::max(0.0, sum_sq[j] / count - shifted_mean * shifted_mean);
  }
}

// row(Op, row) for every row of [r0, r1), over parallel row ranges, Op = Lanes<4> where C is a
// multiple of 4, else Lanes<1>.
template <class Row>
void EachRow(int64_t r0, int64_t r1, int64_t c, Row row) {
  WithLanes(c, [&](auto lanes) {
    using Op = Lanes<decltype(lanes)::value>;
    OverRows(r1 - r0, c, [&](int64_t b0, int64_t b1) {
      for (int64_t r = r0 + b0; r < r0 + b1; ++r) row(Op{}, r);
    });
  });
}

// Normalises rows [r0, r1) of x into y: y = relu((x − μ)·scale + β + residual).
void NormaliseRows(const float* xp,
                   const float* rp,
                   const float* mu,
                   const float* scale,
                   const float* beta,
                   float* yp,
                   int64_t r0,
                   int64_t r1,
                   int64_t c) {
  EachRow(r0, r1, c, [&](auto op, int64_t row) {
    using Op = decltype(op);
    const float* xr = xp + row * c;
    float* yr = yp + row * c;
    const float* rr = rp != nullptr ? rp + row * c : nullptr;
    for (int64_t j = 0; j < c; j += Op::kWidth) {
      auto v = (Op::Load(xr + j) - Op::Load(mu + j)) * Op::Load(scale + j) + Op::Load(beta + j);
      if (rr != nullptr) v = v + Op::Load(rr + j);
      Op::Store(yr + j, Op::Relu(v));
    }
  });
}

// Σ g and Σ g·(x − μ) per channel over rows [r0, r1), g = dy where y > 0.
void GradientSums(const float* xp,
                  const float* yp,
                  const float* dyp,
                  const float* mu,
                  int64_t r0,
                  int64_t r1,
                  int64_t c,
                  std::vector<double>& sum_g,
                  std::vector<double>& sum_gx) {
  WithLanes(c, [&](auto lanes) {
    constexpr int kL = decltype(lanes)::value;
    using Op = Lanes<kL>;
    ChannelSums(
        r1 - r0,
        c,
        [&](int64_t local, float* sg, float* sgx) {
          const int64_t row = r0 + local;
          const float* xr = xp + row * c;
          const float* yr = yp + row * c;
          const float* dr = dyp + row * c;
          for (int64_t j = 0; j < c; j += kL) {
            const auto g = Op::Where(Op::Load(yr + j), Op::Load(dr + j));
            Op::Store(sg + j, Op::Load(sg + j) + g);
            Op::Store(sgx + j, Op::Load(sgx + j) + g * (Op::Load(xr + j) - Op::Load(mu + j)));
          }
        },
        sum_g,
        sum_gx);
  });
}

// dx = scale·(g − a − (x − μ)·b) over rows [r0, r1), and d residual = g where drp is set.
void InputGradientRows(const float* xp,
                       const float* yp,
                       const float* dyp,
                       const float* mu,
                       const float* scale,
                       const float* pa,
                       const float* pb,
                       float* dxp,
                       float* drp,
                       int64_t r0,
                       int64_t r1,
                       int64_t c) {
  EachRow(r0, r1, c, [&](auto op, int64_t row) {
    using Op = decltype(op);
    const float* xr = xp + row * c;
    const float* yr = yp + row * c;
    const float* dr = dyp + row * c;
    float* out = dxp + row * c;
    float* res = drp != nullptr ? drp + row * c : nullptr;
    for (int64_t j = 0; j < c; j += Op::kWidth) {
      const auto g = Op::Where(Op::Load(yr + j), Op::Load(dr + j));
      Op::Store(out + j,
                Op::Load(scale + j) * (g - Op::Load(pa + j) -
                                       (Op::Load(xr + j) - Op::Load(mu + j)) * Op::Load(pb + j)));
      if (res != nullptr) Op::Store(res + j, g);
    }
  });
}

// Segments of rows, each normalised with its own statistics (batch_norm_relu.hpp). A segment
// "trains" (batch statistics, running statistics updated) when training and it has ≥ 2 rows;
// otherwise it is normalised with the running statistics as they stand after the segments before
// it. stats [S, 3, C] float32: μ, invstd, scale per segment.
class BatchNormReluFunction : public torch::autograd::Function<BatchNormReluFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               const torch::Tensor& x_in,
                               const torch::Tensor& weight,
                               const torch::Tensor& bias,
                               const torch::Tensor& residual_in,
                               torch::Tensor running_mean,
                               torch::Tensor running_var,
                               std::vector<int64_t> segments,
                               bool training,
                               double momentum,
                               double eps) {
    const torch::Tensor x = x_in.contiguous();
    const int64_t c = x.size(1);
    const auto count = static_cast<int64_t>(segments.size());
    torch::Tensor stats = torch::empty({count, 3, c}, torch::kFloat32);
    std::vector<int64_t> trained(segments.size(), 0);
    const torch::Tensor gamma = weight.to(torch::kFloat32).contiguous(),
                        b = bias.to(torch::kFloat32).contiguous();
    torch::Tensor y = torch::empty_like(x);
    const torch::Tensor residual =
        residual_in.numel() > 0 ? residual_in.contiguous() : torch::Tensor();
    const float* xp = x.data_ptr<float>();
    const float* rp = residual.defined() ? residual.data_ptr<float>() : nullptr;
    float* yp = y.data_ptr<float>();
    int64_t r0 = 0;
    for (int64_t k = 0; k < count; ++k) {
      const int64_t n = segments[k], r1 = r0 + n;
      std::vector<double> mean, var;
      if (training && n >= 2) {
        trained[k] = 1;
        MeanVariance(xp + r0 * c, n, c, mean, var);
        torch::NoGradGuard no_grad;
        const torch::Tensor m = torch::tensor(mean, torch::kFloat64).to(torch::kFloat32);
        const torch::Tensor v = torch::tensor(var, torch::kFloat64) *
                                (static_cast<double>(n) / static_cast<double>(n - 1));
        running_mean.mul_(1.0 - momentum).add_(m, momentum);
        running_var.mul_(1.0 - momentum).add_(v.to(torch::kFloat32), momentum);
      } else {
        const torch::Tensor rm = running_mean.to(torch::kFloat64).contiguous(),
                            rv = running_var.to(torch::kFloat64).contiguous();
        mean.assign(rm.data_ptr<double>(), rm.data_ptr<double>() + c);
        var.assign(rv.data_ptr<double>(), rv.data_ptr<double>() + c);
      }
      // Per channel (float32 [C] each): μ, invstd = 1/√(σ² + eps), scale = γ·invstd.
      float* s = stats.data_ptr<float>() + k * 3 * c;
      for (int64_t j = 0; j < c; ++j) {
        const double invstd = 1.0 / std::sqrt(var[j] + eps);
        s[j] = static_cast<float>(mean[j]);
        s[c + j] = static_cast<float>(invstd);
        s[2 * c + j] = static_cast<float>(static_cast<double>(gamma.data_ptr<float>()[j]) * invstd);
      }
      NormaliseRows(xp, rp, s, s + 2 * c, b.data_ptr<float>(), yp, r0, r1, c);
      r0 = r1;
    }
    ctx->save_for_backward({x, y, stats});
    ctx->saved_data["segments"] = segments;
    ctx->saved_data["trained"] = trained;
    ctx->saved_data["residual"] = residual.defined();
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& y = saved[1];
    const torch::Tensor& stats = saved[2];
    const std::vector<int64_t> segments = ctx->saved_data["segments"].toIntVector();
    const std::vector<int64_t> trained = ctx->saved_data["trained"].toIntVector();
    const torch::Tensor dy = grad_outputs[0].contiguous();
    const int64_t c = x.size(1);
    const float* xp = x.data_ptr<float>();
    const float* yp = y.data_ptr<float>();
    const float* dyp = dy.data_ptr<float>();
    const bool want_residual = ctx->saved_data["residual"].toBool() && ctx->needs_input_grad(3);
    torch::Tensor dx = torch::empty_like(x);
    torch::Tensor dres = want_residual ? torch::empty_like(x) : torch::Tensor();
    float* dxp = dx.data_ptr<float>();
    float* drp = want_residual ? dres.data_ptr<float>() : nullptr;
    std::vector<double> grad_beta(static_cast<std::size_t>(c), 0.0),
        grad_gamma(static_cast<std::size_t>(c), 0.0);
    int64_t r0 = 0;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const int64_t n = segments[k], r1 = r0 + n;
      const float* mu = stats.data_ptr<float>() + static_cast<int64_t>(k) * 3 * c;
      const float* invstd = mu + c;
      const float* scale = mu + 2 * c;
      std::vector<double> sum_g, sum_gx;
      GradientSums(xp, yp, dyp, mu, r0, r1, c, sum_g, sum_gx);
      // dβ = Σ g, dγ = Σ g·x̂; a = Σg/N, b = invstd²·Σg(x − μ)/N for a trained segment, else 0.
      std::vector<float> a(static_cast<std::size_t>(c), 0.0f), b(static_cast<std::size_t>(c), 0.0f);
      for (int64_t j = 0; j < c; ++j) {
        grad_beta[j] += sum_g[j];
        grad_gamma[j] += sum_gx[j] * static_cast<double>(invstd[j]);
        if (trained[k] != 0) {
          a[j] = static_cast<float>(sum_g[j] / static_cast<double>(n));
          b[j] = static_cast<float>(static_cast<double>(invstd[j]) * invstd[j] * sum_gx[j] /
                                    static_cast<double>(n));
        }
      }
      InputGradientRows(xp, yp, dyp, mu, scale, a.data(), b.data(), dxp, drp, r0, r1, c);
      r0 = r1;
    }
    return {dx,
            torch::tensor(grad_gamma, torch::kFloat64).to(torch::kFloat32),
            torch::tensor(grad_beta, torch::kFloat64).to(torch::kFloat32),
            dres,
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor()};
  }
};

}  // namespace

torch::Tensor FusedBatchNormRelu(const torch::Tensor& x,
                                 const torch::Tensor& weight,
                                 const torch::Tensor& bias,
                                 const torch::Tensor& residual,
                                 torch::Tensor& running_mean,
                                 torch::Tensor& running_var,
                                 const std::vector<int64_t>& segments,
                                 bool training,
                                 double momentum,
                                 double eps) {
  RECORD_FUNCTION("teflow::batch_norm_relu", std::vector<c10::IValue>());
  // (LibTorch 1.13's custom functions take no undefined tensor input: an empty one stands for
  // "no residual".)
  return BatchNormReluFunction::apply(
      x,
      weight,
      bias,
      residual.defined() ? residual : torch::empty({0}, x.options()),
      running_mean,
      running_var,
      segments,
      training,
      momentum,
      eps);
}

}  // namespace teflow::sparse
