// teflow/testing/finite_difference.hpp — gradient checks for plugin tests (header-only).
//
// MaxGradientError compares autograd's gradient of a scalar function with symmetric finite
// differences, in float64, entry by entry, and returns the largest absolute difference. Use it in a
// loss plugin's test:
//   EXPECT_LT(teflow::testing::MaxGradientError(f, x), 1e-6);
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <functional>

namespace teflow::testing {

/// `f` maps a tensor shaped like `x` to a [] scalar. `x` is copied to float64; f must accept that.
inline double MaxGradientError(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                               const torch::Tensor& x,
                               double step = 1e-6) {
  torch::Tensor point = x.detach().to(torch::kFloat64).clone().requires_grad_(true);
  torch::Tensor value = f(point);
  torch::Tensor analytic = torch::autograd::grad({value}, {point})[0].contiguous();
  torch::Tensor flat = point.detach().clone().view(-1);
  double worst = 0.0;
  auto a = analytic.view(-1);
  for (int64_t i = 0; i < flat.numel(); ++i) {
    const double original = flat[i].item<double>();
    flat[i] = original + step;
    const double plus = f(flat.view(x.sizes())).item<double>();
    flat[i] = original - step;
    const double minus = f(flat.view(x.sizes())).item<double>();
    flat[i] = original;
    const double numeric = (plus - minus) / (2.0 * step);
    worst = std::max(worst, std::abs(numeric - a[i].item<double>()));
  }
  return worst;
}

}  // namespace teflow::testing
