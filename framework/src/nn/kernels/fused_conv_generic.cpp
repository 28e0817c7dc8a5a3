// The portable fused sparse-convolution kernels (fused_conv_kernels.hpp): plain loops for float32
// and float64 at every width, compiled for baseline x86-64. The reference the SIMD variants are
// tested against, and the path for widths that are not a multiple of 8.
#include "fused_conv_kernels.hpp"

namespace teflow::sparse::kernels {
namespace {

template <class T>
void Forward(const ForwardArgs& a, int64_t b0, int64_t b1) {
  const RowBlocks& plan = *a.plan;
  const T* x = static_cast<const T*>(a.x);
  const T* w = static_cast<const T*>(a.w);
  T* y = static_cast<T*>(a.y);
  const int64_t cin = a.cin, cout = a.cout, stride = plan.blocks + 1;
  for (int64_t b = b0; b < b1; ++b) {
    const int64_t first = b * plan.block_rows;
    const int64_t last =
        first + plan.block_rows < plan.num_out ? first + plan.block_rows : plan.num_out;
    for (int64_t o = first; o < last; ++o)
      for (int64_t j = 0; j < cout; ++j) y[o * cout + j] = T(0);
    for (int64_t r = 0; r < plan.offsets; ++r) {
      const T* wr = w + r * cin * cout;
      for (int64_t p = plan.bounds[r * stride + b]; p < plan.bounds[r * stride + b + 1]; ++p) {
        const T* xi = x + plan.in[p] * cin;
        T* yo = y + plan.out[p] * cout;
        for (int64_t c = 0; c < cin; ++c) {
          const T s = xi[c];
          const T* wc = wr + c * cout;
          for (int64_t j = 0; j < cout; ++j) yo[j] += s * wc[j];
        }
      }
    }
  }
}

template <class T>
void WeightGrad(const WeightGradArgs& a) {
  const T* x = static_cast<const T*>(a.x);
  const T* dy = static_cast<const T*>(a.dy);
  T* dw = static_cast<T*>(a.dw);
  const int64_t cin = a.cin, cout = a.cout;
  for (int64_t p = a.p0; p < a.p1; ++p) {
    const T* xi = x + a.in[p] * cin;
    const T* d = dy + a.out[p] * cout;
    for (int64_t c = 0; c < cin; ++c) {
      const T s = xi[c];
      T* row = dw + c * cout;
      for (int64_t j = 0; j < cout; ++j) row[j] += s * d[j];
    }
  }
}

bool AnyWidth(int64_t) { return true; }

}  // namespace

KernelSet GenericKernelsFloat() {
  return {"generic", &Forward<float>, &WeightGrad<float>, &AnyWidth};
}

KernelSet GenericKernelsDouble() {
  return {"generic", &Forward<double>, &WeightGrad<double>, &AnyWidth};
}

}  // namespace teflow::sparse::kernels
