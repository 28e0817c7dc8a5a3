// Private: relu(batch_norm(x) + residual) as one autograd function on the CPU in float32
// (SparseBatchNormImpl::forward_relu, teflow/nn/sparse_batch_norm.hpp).
//
// x [N, C] float32 (N ≥ 2 in training), weight γ, bias β, running statistics [C] float32,
// residual [N, C] or undefined. Per channel c:
//   training   μ = Σ x / N, σ² = Σ (x − μ)² / N (biased; one pass: float sums of x − x_0 and
//              (x − x_0)² over blocks of rows, added in float64), running_mean ← (1 −
//              m)·running_mean + m·μ, running_var ← (1 − m)·running_var + m·σ²·N/(N − 1)
//              (LibTorch's rule);
//   eval       μ, σ² = the running statistics, which stay unchanged;
//   y = max(0, (x − μ)·γ/√(σ² + eps) + β + residual)                      (one pass)
// Backward, g = dy ⊙ [y > 0], x̂ = (x − μ)/√(σ² + eps):
//   dβ = Σ g, dγ = Σ g·x̂, d residual = g,
//   dx = γ/√(σ² + eps) · (g − Σ g / N − x̂ · Σ g·x̂ / N)   in training,  γ/√(σ² + eps) · g  in eval
// (one reduction pass, one elementwise pass).
#pragma once

#include <torch/types.h>

namespace teflow::sparse {

torch::Tensor FusedBatchNormRelu(const torch::Tensor& x,
                                 const torch::Tensor& weight,
                                 const torch::Tensor& bias,
                                 const torch::Tensor& residual,
                                 torch::Tensor& running_mean,
                                 torch::Tensor& running_var,
                                 bool training,
                                 double momentum,
                                 double eps);

}  // namespace teflow::sparse
