// Private: the fused CPU sparse convolution (ConvBackend::kCpuFused of teflow/nn/sparse_conv.hpp).
#pragma once

#include <torch/types.h>

#include "teflow/nn/rulebook.hpp"

namespace teflow::sparse {

/// out [rulebook.num_out, C_out] = Σ_r scatter(gather(x, in_r) · weight[r], out_r), differentiable
/// in x [N_in, C_in] and weight [K, C_in, C_out] (CPU, float32 or float64, same dtype, contiguous
/// or not).
torch::Tensor ApplyFused(const torch::Tensor& x, const torch::Tensor& weight, const Rulebook& rb);

}  // namespace teflow::sparse
