// Clipped Gaussian noise in the standard library's draws (teflow/core/normal_noise.hpp). This file
// is compiled with -ffp-contract=off: a fused multiply-add in r² = x² + y² or 2u − 1 would move
// values by an ulp and the draws off the standard ones. Every vector operation below (conversion,
// multiply, add, divide, square root, compare and blend) is exact or correctly rounded as its
// scalar form, so the AVX-512 path gives the generic path's values bit for bit.
#include "teflow/core/normal_noise.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

constexpr double kBelowOne = 0x1.fffffffffffffp-1;  // nextafter(1, 0)

// The disc points of the attempts kept, one array per coordinate.
struct Disc {
  double* x;
  double* y;
  double* r2;
};

// One round of attempts: bits[0, 2·attempts) are the uniforms' 64-bit outputs, attempt i takes
// bits[2i] (x) and bits[2i + 1] (y). u = generate_canonical<double, 53>: the output rounded to a
// double, times 2^-64 (exact), a 1 replaced by the largest double below 1, as libstdc++ does; then
// 2u − 1, r² = x² + y², and the attempt is kept when 0 < r² <= 1. Appends the kept ones at
// disc[have, ...) and returns the new count.
std::int64_t AcceptGeneric(const std::uint64_t* bits,
                           std::int64_t attempts,
                           const Disc& disc,
                           std::int64_t have) {
  for (std::int64_t i = 0; i < attempts; ++i) {  // writes at `have` < pairs, kept or not
    double ux = static_cast<double>(bits[2 * i]) * 0x1p-64;
    double uy = static_cast<double>(bits[2 * i + 1]) * 0x1p-64;
    ux = ux >= 1.0 ? kBelowOne : ux;
    uy = uy >= 1.0 ? kBelowOne : uy;
    const double x = 2.0 * ux - 1.0, y = 2.0 * uy - 1.0;
    const double s = x * x + y * y;
    disc.x[have] = x;
    disc.y[have] = y;
    disc.r2[have] = s;
    have += (s > 1.0 || s == 0.0) ? 0 : 1;
  }
  return have;
}

// 2u − 1 of eight outputs, as AcceptGeneric computes it.
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline __m512d CentredAvx512(__m512i words) {
  const __m512d u = _mm512_mul_pd(_mm512_cvtepu64_pd(words), _mm512_set1_pd(0x1p-64));
  const __mmask8 is_one = _mm512_cmp_pd_mask(u, _mm512_set1_pd(1.0), _CMP_GE_OQ);
  return _mm512_sub_pd(_mm512_mul_pd(_mm512_set1_pd(2.0),
                                     _mm512_mask_blend_pd(is_one, u, _mm512_set1_pd(kBelowOne))),
                       _mm512_set1_pd(1.0));
}

// The same, eight attempts at a time: the pairs split into x and y lanes, kept lanes compressed.
__attribute__((target("avx512f,avx512dq,avx512vl"))) std::int64_t AcceptAvx512(
    const std::uint64_t* bits, std::int64_t attempts, const Disc& disc, std::int64_t have) {
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
  const __m512i even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0),
                odd = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
  std::int64_t i = 0;
  for (; i + 8 <= attempts; i += 8) {
    const __m512i lo = _mm512_loadu_si512(bits + 2 * i), hi = _mm512_loadu_si512(bits + 2 * i + 8);
    const __m512d x = CentredAvx512(_mm512_permutex2var_epi64(lo, even, hi));
    const __m512d y = CentredAvx512(_mm512_permutex2var_epi64(lo, odd, hi));
    const __m512d s = _mm512_add_pd(_mm512_mul_pd(x, x), _mm512_mul_pd(y, y));
    const __mmask8 keep =
        _mm512_cmp_pd_mask(s, one, _CMP_LE_OQ) & _mm512_cmp_pd_mask(s, zero, _CMP_NEQ_OQ);
    // Compressed in registers and stored whole (a masked compress into memory is slow on some
    // CPUs); the lanes past the kept ones land in the arrays' 8 spare slots or are overwritten.
    _mm512_storeu_pd(disc.x + have, _mm512_maskz_compress_pd(keep, x));
    _mm512_storeu_pd(disc.y + have, _mm512_maskz_compress_pd(keep, y));
    _mm512_storeu_pd(disc.r2 + have, _mm512_maskz_compress_pd(keep, s));
    have += _mm_popcnt_u32(keep);
  }
  return AcceptGeneric(bits + 2 * i, attempts - i, disc, have);
}

// One block of the second pass: out[2j] = y_j·m_j, out[2j + 1] = x_j·m_j for j in [begin, end),
// m = √(−2 ln r² / r²), each value times sigma plus the mean 0, clipped and rounded to float;
// `last_y_only`: the pair at end − 1 gives only its first value (an odd count). log_r2 holds
// ln r² of the pairs from `begin`.
struct PolarBlock {
  Disc disc;
  const double* log_r2;
  std::int64_t begin, end;
  bool last_y_only;
  double sigma, clip;
  float* out;
};

inline float ScaledClipped(double v, double m, double sigma, double clip) {
  return static_cast<float>(std::clamp(v * m * sigma + 0.0, -clip, clip));
}

void PolarGeneric(const PolarBlock& b) {
  for (std::int64_t j = b.begin; j < b.end; ++j) {
    const double m = std::sqrt(-2 * b.log_r2[j - b.begin] / b.disc.r2[j]);
    b.out[2 * j] = ScaledClipped(b.disc.y[j], m, b.sigma, b.clip);
    if (!b.last_y_only || j + 1 < b.end)
      b.out[2 * j + 1] = ScaledClipped(b.disc.x[j], m, b.sigma, b.clip);
  }
}

// The same, eight pairs at a time (the divide, square root, blends and float conversion are the
// scalar operations' correctly rounded vector forms; clamp(v, lo, hi) = v < lo ? lo : hi < v ? hi
// : v). The masked forms of the intrinsics: the unmasked ones trip GCC 12's -Wmaybe-uninitialized
// (its bug 105593).
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline __m256 ScaledClippedAvx512(
    __m512d v, __m512d m, __m512d sigma, __m512d lo, __m512d hi) {
  const __m512d value =
      _mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(v, m), sigma), _mm512_setzero_pd());
  __m512d c = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(hi, value, _CMP_LT_OQ), value, hi);
  c = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(value, lo, _CMP_LT_OQ), c, lo);
  return _mm512_mask_cvtpd_ps(_mm256_setzero_ps(), 0xFF, c);
}

__attribute__((target("avx512f,avx512dq,avx512vl"))) void PolarAvx512(const PolarBlock& b) {
  const Disc& disc = b.disc;
  const double* log_r2 = b.log_r2;
  const std::int64_t begin = b.begin;
  float* out = b.out;
  const std::int64_t full = b.last_y_only ? b.end - 1 : b.end;
  const __m512d minus_two = _mm512_set1_pd(-2.0), s = _mm512_set1_pd(b.sigma),
                lo = _mm512_set1_pd(-b.clip), hi = _mm512_set1_pd(b.clip);
  const __m512i interleave = _mm512_set_epi32(15, 7, 14, 6, 13, 5, 12, 4, 11, 3, 10, 2, 9, 1, 8, 0);
  std::int64_t j = begin;
  for (; j + 8 <= full; j += 8) {
    const __m512d r2 = _mm512_loadu_pd(disc.r2 + j);
    const __m512d m = _mm512_mask_sqrt_pd(
        _mm512_setzero_pd(),
        0xFF,
        _mm512_div_pd(_mm512_mul_pd(minus_two, _mm512_loadu_pd(log_r2 + (j - begin))), r2));
    const __m256 first = ScaledClippedAvx512(_mm512_loadu_pd(disc.y + j), m, s, lo, hi);
    const __m256 second = ScaledClippedAvx512(_mm512_loadu_pd(disc.x + j), m, s, lo, hi);
    const __m512 both =
        _mm512_insertf32x8(_mm512_insertf32x8(_mm512_setzero_ps(), first, 0), second, 1);
    _mm512_storeu_ps(out + 2 * j, _mm512_maskz_permutexvar_ps(0xFFFF, interleave, both));
  }
  PolarBlock rest = b;  // the last pairs of the block one by one
  rest.log_r2 = log_r2 + (j - begin);
  rest.begin = j;
  PolarGeneric(rest);
}

}  // namespace

void FillClippedNormal(
    Mt19937_64& rng, double sigma, double clip, float* out, std::int64_t count, int threads) {
  if (!(sigma >= 0) || !(clip >= 0))
    throw Error("clipped normal noise: sigma and clip must be >= 0, got " + std::to_string(sigma) +
                " and " + std::to_string(clip));
  if (count <= 0) return;
  const std::int64_t pairs = (count + 1) / 2;
  // Scratch kept per thread between calls: fresh buffers of this size cost more in page faults
  // and zeroing than the draws themselves.
  thread_local std::vector<double> x, y, r2;
  thread_local std::vector<std::uint64_t> bits;
  const auto at_least = [](auto& v, std::int64_t n) {
    if (static_cast<std::int64_t>(v.size()) < n) v.resize(static_cast<std::size_t>(n));
  };
  for (auto* v : {&x, &y, &r2}) at_least(*v, pairs + 8);  // + 8: AcceptAvx512's whole stores
  const Disc disc{x.data(), y.data(), r2.data()};
  const bool wide = RandomKernelsVectorized();
  // Every attempt takes two uniforms, accepted or not, so the attempts sit at fixed positions of
  // the stream; asking each round for as many attempts as pairs are still missing never draws a
  // uniform the standard loop would not, and never keeps more than `pairs`.
  std::int64_t have = 0;
  while (have < pairs) {
    const std::int64_t attempts = pairs - have;
    at_least(bits, 2 * attempts);
    rng.Fill(bits.data(), 2 * attempts);
    have = wide ? AcceptAvx512(bits.data(), attempts, disc, have)
                : AcceptGeneric(bits.data(), attempts, disc, have);
  }
  constexpr std::int64_t kBlock = 2048;
  ParallelBlocks(
      pairs, WorkerCount(threads), kBlock, [&](int, std::int64_t begin, std::int64_t end) {
        double log_r2[kBlock];  // the C library's logarithm, one call each (not vectorised)
        for (std::int64_t j = begin; j < end; ++j) log_r2[j - begin] = std::log(disc.r2[j]);
        const bool last_y_only = end == pairs && count % 2 == 1;
        const PolarBlock block{disc, log_r2, begin, end, last_y_only, sigma, clip, out};
        (wide ? PolarAvx512 : PolarGeneric)(block);
      });
}

}  // namespace teflow
