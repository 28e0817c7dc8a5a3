// The AVX-512 (F + VL) fused sparse-convolution kernels (body: fused_conv_simd.inc). Compiled
// with -mavx512f -mavx512vl -mavx2 -mfma -ffp-contract=fast (framework/CMakeLists.txt); called
// only where the CPU has AVX-512 F and VL.
#include "fused_conv_kernels.hpp"

namespace teflow::sparse::kernels {

#define TEFLOW_SIMD_WIDE 1
#include "fused_conv_simd.inc"
#undef TEFLOW_SIMD_WIDE

KernelSet Avx512Kernels() { return {"avx512", &Forward, &WeightGrad, &MultipleOf8}; }

}  // namespace teflow::sparse::kernels
