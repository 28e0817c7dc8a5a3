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
//
// `segments` (row counts summing to N) normalise consecutive row ranges each with its own
// statistics, in order: a segment of ≥ 2 rows in training uses its own μ, σ² and updates the
// running statistics (so K segments update them K times, as K separate calls would); any other
// segment uses the running statistics as they stand after the segments before it (eval mode, or
// fewer than two rows). dγ and dβ sum over the segments. One segment {N} is the plain layer.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <vector>

namespace teflow::sparse {

torch::Tensor FusedBatchNormRelu(const torch::Tensor& x,
                                 const torch::Tensor& weight,
                                 const torch::Tensor& bias,
                                 const torch::Tensor& residual,
                                 torch::Tensor& running_mean,
                                 torch::Tensor& running_var,
                                 const std::vector<int64_t>& segments,
                                 bool training,
                                 double momentum,
                                 double eps);

}  // namespace teflow::sparse
