// The body of the SIMD fused sparse-convolution kernels (fused_conv_kernels.hpp), included by
// fused_conv_avx2.cpp and fused_conv_avx512.cpp, each compiled with its own target flags and
// -ffp-contract=fast (a · b + c becomes one FMA). Before the include, the includer defines
//   TEFLOW_SIMD_WIDE  1 where 16-float (512-bit) vectors are native, else 0.
// Everything is in an anonymous namespace (internal linkage): no inline code is shared with
// another translation unit.
//
// Register blocking: a tile is ROWS pairs × one panel of P output channels (P = lanes · NV), its
// ROWS · NV accumulators in registers; per input channel c the kernel loads the panel of row c of
// W_r once (NV vectors) and broadcasts x[in_p][c] for each of the ROWS pairs:
//   forward:      acc[p][:] += x[in_p][c] · W_r[c][panel]      then out[out_p][panel] += acc[p]
//   weight grad:  acc[c'][:] += x[in_p][c0 + c'] · dy[out_p][panel]   over the pairs p, ROWS
//                 input channels c' at a time, then dW_r[c0 + c'][panel] += acc[c'].
namespace {

typedef float F8 __attribute__((vector_size(32)));
#if TEFLOW_SIMD_WIDE
typedef float F16 __attribute__((vector_size(64)));
#endif

template <class V>
inline V Load(const float* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

template <class V>
inline void Store(float* p, V v) {
  __builtin_memcpy(p, &v, sizeof v);
}

constexpr int Lanes(int bytes) { return bytes / 4; }

// One forward tile of exactly N pairs (N ≤ ROWS), panel of NV vectors at column `col`.
template <class V, int NV, int N>
inline void ForwardTile(
    const float* const* xr, float* const* yr, const float* w, int64_t cin, int64_t cout) {
  constexpr int L = Lanes(sizeof(V));
  V acc[N][NV];
#pragma GCC unroll 16
  for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) acc[i][j] = Load<V>(yr[i] + j * L);
  for (int64_t c = 0; c < cin; ++c) {
    V wv[NV];
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) wv[j] = Load<V>(w + c * cout + j * L);
#pragma GCC unroll 16
    for (int i = 0; i < N; ++i) {
      const float s = xr[i][c];
#pragma GCC unroll 8
      for (int j = 0; j < NV; ++j) acc[i][j] += s * wv[j];
    }
  }
#pragma GCC unroll 16
  for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) Store<V>(yr[i] + j * L, acc[i][j]);
}

// A tile of n < N pairs: the tile of exactly n.
template <class V, int NV, int N>
inline void ForwardTail(
    int n, const float* const* xr, float* const* yr, const float* w, int64_t cin, int64_t cout) {
  if (n == N) {
    ForwardTile<V, NV, N>(xr, yr, w, cin, cout);
  } else if constexpr (N > 1) {
    ForwardTail<V, NV, N - 1>(n, xr, yr, w, cin, cout);
  }
}

template <class V, int NV, int ROWS>
void ForwardPanels(const ForwardArgs& a, int64_t b0, int64_t b1) {
  constexpr int P = Lanes(sizeof(V)) * NV;
  const RowBlocks& plan = *a.plan;
  const float* x = static_cast<const float*>(a.x);
  const float* w = static_cast<const float*>(a.w);
  float* y = static_cast<float*>(a.y);
  const int64_t cin = a.cin, cout = a.cout, stride = plan.blocks + 1;
  const float* xr[ROWS];
  float* yr[ROWS];
  for (int64_t b = b0; b < b1; ++b) {
    const int64_t first = b * plan.block_rows;
    const int64_t last =
        first + plan.block_rows < plan.num_out ? first + plan.block_rows : plan.num_out;
    __builtin_memset(
        y + first * cout, 0, sizeof(float) * static_cast<uint64_t>((last - first) * cout));
    for (int64_t r = 0; r < plan.offsets; ++r) {
      const float* wr = w + r * cin * cout;
      const int64_t end = plan.bounds[r * stride + b + 1];
      for (int64_t p = plan.bounds[r * stride + b]; p < end; p += ROWS) {
        const int n = end - p < ROWS ? static_cast<int>(end - p) : ROWS;
        for (int i = 0; i < n; ++i) {
          xr[i] = x + plan.in[p + i] * cin;
          yr[i] = y + plan.out[p + i] * cout;
        }
        for (int64_t col = 0; col < cout; col += P) {
          if (n == ROWS) {
            ForwardTile<V, NV, ROWS>(xr, yr, wr + col, cin, cout);
          } else {
            ForwardTail<V, NV, ROWS - 1>(n, xr, yr, wr + col, cin, cout);
          }
          for (int i = 0; i < n; ++i) yr[i] += P;  // the next panel reads the same input rows
        }
      }
    }
  }
}

// Weight-gradient tile: input channels [c0, c0 + N) × one panel, over pairs [p0, p1).
template <class V, int NV, int N>
inline void WeightGradTile(const WeightGradArgs& a, int64_t c0, int64_t col) {
  constexpr int L = Lanes(sizeof(V));
  const float* x = static_cast<const float*>(a.x);
  const float* dy = static_cast<const float*>(a.dy);
  float* dw = static_cast<float*>(a.dw);
  const int64_t cin = a.cin, cout = a.cout;
  V acc[N][NV];
#pragma GCC unroll 16
  for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) acc[i][j] = Load<V>(dw + (c0 + i) * cout + col + j * L);
  for (int64_t p = a.p0; p < a.p1; ++p) {
    const float* xi = x + a.in[p] * cin + c0;
    const float* d = dy + a.out[p] * cout + col;
    V dv[NV];
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) dv[j] = Load<V>(d + j * L);
#pragma GCC unroll 16
    for (int i = 0; i < N; ++i) {
      const float s = xi[i];
#pragma GCC unroll 8
      for (int j = 0; j < NV; ++j) acc[i][j] += s * dv[j];
    }
  }
#pragma GCC unroll 16
  for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) Store<V>(dw + (c0 + i) * cout + col + j * L, acc[i][j]);
}

template <class V, int NV, int N>
inline void WeightGradTail(int n, const WeightGradArgs& a, int64_t c0, int64_t col) {
  if (n == N) {
    WeightGradTile<V, NV, N>(a, c0, col);
  } else if constexpr (N > 1) {
    WeightGradTail<V, NV, N - 1>(n, a, c0, col);
  }
}

template <class V, int NV, int ROWS>
void WeightGradPanels(const WeightGradArgs& a) {
  constexpr int P = Lanes(sizeof(V)) * NV;
  // Pairs in chunks whose rows stay in L1/L2 while every input-channel tile sweeps them.
  constexpr int64_t kChunk = 256;
  for (int64_t q0 = a.p0; q0 < a.p1; q0 += kChunk) {
    WeightGradArgs chunk = a;
    chunk.p0 = q0;
    chunk.p1 = q0 + kChunk < a.p1 ? q0 + kChunk : a.p1;
    for (int64_t col = 0; col < a.cout; col += P) {
      for (int64_t c0 = 0; c0 < a.cin; c0 += ROWS) {
        const int n = a.cin - c0 < ROWS ? static_cast<int>(a.cin - c0) : ROWS;
        if (n == ROWS) {
          WeightGradTile<V, NV, ROWS>(chunk, c0, col);
        } else {
          WeightGradTail<V, NV, ROWS - 1>(n, chunk, c0, col);
        }
      }
    }
  }
}

bool MultipleOf8(int64_t cout) { return cout > 0 && cout % 8 == 0; }

// The widest panel that divides cout, with its tile height (accumulators + one row of W within
// the register file: 16 registers for AVX2, 32 for AVX-512).
void Forward(const ForwardArgs& a, int64_t b0, int64_t b1) {
#if TEFLOW_SIMD_WIDE
  if (a.cout % 64 == 0) return ForwardPanels<F16, 4, 6>(a, b0, b1);
  if (a.cout % 32 == 0) return ForwardPanels<F16, 2, 12>(a, b0, b1);
  if (a.cout % 16 == 0) return ForwardPanels<F16, 1, 12>(a, b0, b1);
  return ForwardPanels<F8, 1, 12>(a, b0, b1);
#else
  if (a.cout % 32 == 0) return ForwardPanels<F8, 4, 3>(a, b0, b1);
  if (a.cout % 16 == 0) return ForwardPanels<F8, 2, 6>(a, b0, b1);
  return ForwardPanels<F8, 1, 8>(a, b0, b1);
#endif
}

void WeightGrad(const WeightGradArgs& a) {
#if TEFLOW_SIMD_WIDE
  if (a.cout % 64 == 0) return WeightGradPanels<F16, 4, 6>(a);
  if (a.cout % 32 == 0) return WeightGradPanels<F16, 2, 12>(a);
  if (a.cout % 16 == 0) return WeightGradPanels<F16, 1, 12>(a);
  return WeightGradPanels<F8, 1, 12>(a);
#else
  if (a.cout % 32 == 0) return WeightGradPanels<F8, 4, 3>(a);
  if (a.cout % 16 == 0) return WeightGradPanels<F8, 2, 6>(a);
  return WeightGradPanels<F8, 1, 8>(a);
#endif
}

}  // namespace
