// teflow/nn/sparse_conv.hpp — sparse convolutions on LibTorch: submanifold, strided (kernel =
// stride) and the paired inverse, as torch::nn modules (semantics: teflow/nn/rulebook.hpp).
//
// The product is out[out_r] += x[in_r] · W_r per kernel offset r (x [N_in, C_in],
// W [K, C_in, C_out], out [N_out, C_out]). Three back ends give the same numbers (tests):
//   kCpuFused (the CPU default): one parallel region per convolution; threads own blocks of
//     output rows and, per offset, multiply the block's pairs by W_r in register tiles read
//     straight from the input rows and added into the output rows (no gather buffer, no scatter
//     pass); backward dX is the same kernel over the transposed pairs (a submanifold rulebook's
//     own pairs, offsets mirrored), dW_r = x[in_r]ᵀ · dout[out_r] in per-thread accumulators.
//     AVX2 + FMA and AVX-512 variants are chosen at run time (teflow/nn/kernel_isa.hpp); float64
//     and widths that are not a multiple of 8 run the generic loops.
//   kCpuGemm: per offset, gather x[in_r] into a buffer, one BLAS GEMM with W_r, add into out;
//     backward dW_r = x[in_r]ᵀ · dout[out_r], dx[in_r] += dout[out_r] · W_rᵀ (the previous CPU
//     path).
//   kTorchOps (other devices): index_select → mm → index_add through LibTorch, autograd's backward.
// Weight layout [K, C_in, C_out]; spconv's KRSC checkpoint layout [C_out, k_x, k_y, k_z, C_in]
// maps to it by permute(1, 2, 3, 4, 0) and a reshape (spconv's 1×1 SubM special case reads its raw
// buffer as [C_in, C_out] directly). Initialisation as spconv: W, b ~ U(−1/√fan_in, 1/√fan_in),
// fan_in = C_in·K.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/nn/rulebook.hpp"
#include "teflow/nn/sparse_tensor.hpp"

namespace teflow::sparse {

/// How the product is computed: kAuto = kCpuFused on the CPU, LibTorch ops elsewhere.
enum class ConvBackend { kAuto, kCpuFused, kCpuGemm, kTorchOps };

/// The back end kAuto runs on the CPU: kCpuFused unless set here or by TEFLOW_CONV_BACKEND
/// (cpu_fused, cpu_gemm, torch_ops; to compare with the other paths: tests, benchmarks, a whole
/// training run). Process-wide; ConfigError for kAuto or an unknown TEFLOW_CONV_BACKEND.
TEFLOW_API void SetCpuConvBackend(ConvBackend backend);
TEFLOW_API ConvBackend CpuConvBackend();
/// "auto", "cpu_fused", "cpu_gemm", "torch_ops".
TEFLOW_API const char* ConvBackendName(ConvBackend backend);
/// The back end named `name` (one of ConvBackendName's); ConfigError listing the names otherwise.
TEFLOW_API ConvBackend ConvBackendNamed(const std::string& name);

/// out [rulebook.num_out, C_out] = Σ_r scatter(gather(x, in_r) · weight[r], out_r). Differentiable
/// in x and weight.
TEFLOW_API torch::Tensor ApplyRulebook(const torch::Tensor& x,
                                       const torch::Tensor& weight,
                                       const Rulebook& rulebook,
                                       ConvBackend backend = ConvBackend::kAuto);

/// Multiply–adds of one application: Σ_r pairs_r · C_in · C_out (the useful work; ×2 for FLOPs).
TEFLOW_API int64_t RulebookMacs(const Rulebook& rulebook,
                                int64_t in_channels,
                                int64_t out_channels);

/// Submanifold convolution, odd kernel per axis (3×3×3, 3×3×3×1, 1×1×1×3, all-ones = 1×1).
class TEFLOW_API SubMConvImpl : public torch::nn::Module {
 public:
  SubMConvImpl(int64_t in_channels,
               int64_t out_channels,
               std::vector<int64_t> kernel,
               bool bias = false);
  SparseTensor forward(const SparseTensor& x);
  torch::Tensor weight;  ///< [K, C_in, C_out]
  torch::Tensor bias;    ///< [C_out] or undefined
  ConvBackend backend = ConvBackend::kAuto;

 private:
  std::vector<int64_t> kernel_;
};
TORCH_MODULE(SubMConv);

/// Strided sparse convolution with kernel = stride per axis, no padding, no bias.
class TEFLOW_API SparseDownConvImpl : public torch::nn::Module {
 public:
  SparseDownConvImpl(int64_t in_channels, int64_t out_channels, std::vector<int64_t> kernel);
  SparseTensor forward(const SparseTensor& x);
  torch::Tensor weight;  ///< [K, C_in, C_out]
  ConvBackend backend = ConvBackend::kAuto;

 private:
  std::vector<int64_t> kernel_;
};
TORCH_MODULE(SparseDownConv);

/// Inverse of a SparseDownConv with the same kernel: maps `x` (that convolution's output sites)
/// back onto `fine` (its input sites, same row order). No bias.
class TEFLOW_API SparseInverseConvImpl : public torch::nn::Module {
 public:
  SparseInverseConvImpl(int64_t in_channels, int64_t out_channels, std::vector<int64_t> kernel);
  SparseTensor forward(const SparseTensor& x, const SparseTensor& fine);
  torch::Tensor weight;  ///< [K, C_in, C_out]
  ConvBackend backend = ConvBackend::kAuto;

 private:
  std::vector<int64_t> kernel_;
};
TORCH_MODULE(SparseInverseConv);

/// Product of the kernel extents.
TEFLOW_API int64_t KernelVolume(const std::vector<int64_t>& kernel);

}  // namespace teflow::sparse
