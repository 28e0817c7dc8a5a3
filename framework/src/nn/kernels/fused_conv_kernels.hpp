// Private: the fused CPU kernels of the sparse convolutions (teflow/nn/sparse_conv.hpp) on plain
// pointers. Every instruction-set variant is its own translation unit compiled with its own target
// flags (fused_conv_avx2.cpp, fused_conv_avx512.cpp), so nothing here may include a LibTorch or
// standard-library header whose inline code the variants would then compile for their target
// (the linker could pick that copy for the whole library); they share only these declarations.
//
// The product of one convolution, out[o] = Σ_(i, o, r) x[i] · W_r (x [N_in, C_in] row-major,
// W [K, C_in, C_out], out [N_out, C_out]), is computed output-row block by output-row block:
//   RowBlocks: the pairs of offset r are in[p], out[p] for p in [start[r], start[r + 1]), in
//   ascending output row within the offset; the pairs of offset r whose output lies in block b
//   (rows [b·B, (b + 1)·B)) are p in [bounds[r·(nb + 1) + b], bounds[r·(nb + 1) + b + 1]).
// A thread owns whole blocks, so the accumulation into out has no conflicts. Within an offset
// every output row appears once, so a tile of pairs writes distinct rows.
#pragma once

#include <cstdint>

namespace teflow::sparse::kernels {

struct RowBlocks {
  const int64_t* in = nullptr;      ///< [P] input row of every pair
  const int64_t* out = nullptr;     ///< [P] output row of every pair
  const int64_t* bounds = nullptr;  ///< [K, nb + 1] pair ranges per (offset, block)
  int64_t offsets = 0;              ///< K
  int64_t blocks = 0;               ///< nb = ceil(num_out / block_rows)
  int64_t block_rows = 0;           ///< B
  int64_t num_out = 0;
};

/// The output rows of blocks [b0, b1) = Σ over their pairs of x[in] · w[r]; rows without a pair
/// are set to 0. dtype: float32, or float64 for the generic kernels.
struct ForwardArgs {
  const RowBlocks* plan = nullptr;
  const void* x = nullptr;  ///< [*, cin]
  const void* w = nullptr;  ///< [K, cin, cout]: offset r of the plan uses w[r]
  void* y = nullptr;        ///< [num_out, cout]
  int64_t cin = 0, cout = 0;
};

/// dw[r] += Σ_{p in [p0, p1)} x[in[p]]ᵀ · dy[out[p]], every p of [p0, p1) in offset r.
struct WeightGradArgs {
  const int64_t* in = nullptr;
  const int64_t* out = nullptr;
  int64_t p0 = 0, p1 = 0;
  const void* x = nullptr;   ///< [*, cin]
  const void* dy = nullptr;  ///< [*, cout]
  void* dw = nullptr;        ///< [cin, cout]: the slice of offset r
  int64_t cin = 0, cout = 0;
};

using ForwardFn = void (*)(const ForwardArgs& args, int64_t b0, int64_t b1);
using WeightGradFn = void (*)(const WeightGradArgs& args);

/// One instruction set's float32 kernels (any C_in; C_out a multiple of 8, else `supports` is
/// false and the caller uses the generic kernels).
struct KernelSet {
  const char* name;
  ForwardFn forward;
  WeightGradFn weight_grad;
  bool (*supports)(int64_t cout);
};

/// Portable loops (baseline x86-64), float32 and float64, every width.
KernelSet GenericKernelsFloat();
KernelSet GenericKernelsDouble();
/// AVX2 + FMA, float32 (compiled with -mavx2 -mfma; call only where the CPU has both).
KernelSet Avx2Kernels();
/// AVX-512 F + VL, float32 (compiled with -mavx512f -mavx512vl; call only where the CPU has them).
KernelSet Avx512Kernels();

}  // namespace teflow::sparse::kernels

namespace teflow::sparse::kernels {

/// The float32 kernels of the variant in use (teflow/nn/kernel_isa.hpp; kernel_isa.cpp).
KernelSet ActiveFloatKernels();

}  // namespace teflow::sparse::kernels
