// The AVX2 + FMA fused sparse-convolution kernels (body: fused_conv_simd.inc). Compiled with
// -mavx2 -mfma -ffp-contract=fast (framework/CMakeLists.txt); called only where the CPU has both.
#include "fused_conv_kernels.hpp"

namespace teflow::sparse::kernels {

#define TEFLOW_SIMD_WIDE 0
#include "fused_conv_simd.inc"
#undef TEFLOW_SIMD_WIDE

KernelSet Avx2Kernels() { return {"avx2", &Forward, &WeightGrad, &MultipleOf8}; }

}  // namespace teflow::sparse::kernels
