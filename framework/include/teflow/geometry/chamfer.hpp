// teflow/geometry/chamfer.hpp — the truncated chamfer distance of the reference's self-supervised
// losses (reference/networks-losses-training.md §4.1), differentiable through LibTorch.
//
//   d0_i = min_j ‖a_i − b_j‖²,   d1_j = min_i ‖a_i − b_j‖²          (squared distances)
//   τ ≤ 0:  L = mean_i d0_i + mean_j d1_j
//   τ > 0:  L = mean_{i: d0_i ≤ τ} d0_i + mean_{j: d1_j ≤ τ} d1_j     (τ is a SQUARED distance:
//           τ = 4 keeps pairs within 2 m; points beyond are excluded, not clamped)
//
// The nearest neighbours are found without gradient (k-d tree; with τ > 0 a search bounded by τ,
// which prunes far queries early: a point with no partner within τ gets index −1 and d = +inf,
// the same loss as an unbounded search that then excludes it); the distances are then
// recomputed from the coordinates, so the gradient is the reference's: ∂L/∂a_i = 2 (a_i − b_nn(i))
// / |kept0| from the first term, with the opposite sign on b, and symmetrically for the second.
// As in the reference, a direction with no point within τ makes L NaN (the trainer skips NaN
// terms). a: [N, 3], b: [M, 3], float32 or float64, same dtype; N, M > 0.
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API ChamferTerms {
  torch::Tensor loss;    ///< [] the value above
  torch::Tensor dist0;   ///< [N] d0 (differentiable); +inf beyond τ when τ > 0
  torch::Tensor dist1;   ///< [M] d1 (differentiable); +inf beyond τ when τ > 0
  torch::Tensor index0;  ///< [N] int64 nearest b of each a (−1 beyond τ when τ > 0)
  torch::Tensor index1;  ///< [M] int64 nearest a of each b (−1 beyond τ when τ > 0)
};

TEFLOW_API ChamferTerms TruncatedChamfer(const torch::Tensor& a,
                                         const torch::Tensor& b,
                                         double truncate = -1.0,
                                         int threads = 0);

}  // namespace teflow
