// teflow/core/normal_noise.hpp — clipped Gaussian noise, drawn fast and exactly as the standard
// library draws it. FillClippedNormal(rng, sigma, clip, out, count) writes
//
//   out[i] = float(clamp(normal(rng), −clip, clip)),   i = 0 … count − 1,
//
// for one fresh std::normal_distribution<double> normal(0, sigma): with libstdc++ the same floats,
// and rng left in the same state, as that loop over std::mt19937_64 seeded alike (tested). The
// method is libstdc++'s, Marsaglia's polar method: pairs of uniforms u = generate_canonical<double>
// (one 64-bit output each), (x, y) = 2u − 1 until r² = x² + y² lies in (0, 1], then y·m and x·m
// with m = √(−2 ln r² / r²), in that order (an odd count drops the last x·m).
//
// Fast because the steps are split: the uniforms in bulk (Mt19937_64::Fill), their conversion to
// doubles in vector registers where the CPU has AVX-512, the rejection in one pass, then the
// logarithms and square roots on `threads` cores (0 = all). The logarithm is the C library's, so
// every value is the standard one bit for bit. out: `count` floats; sigma >= 0, clip >= 0.
#pragma once

#include <cstdint>

#include "teflow/core/export.hpp"
#include "teflow/core/random_engine.hpp"

namespace teflow {

TEFLOW_API void FillClippedNormal(
    Mt19937_64& rng, double sigma, double clip, float* out, std::int64_t count, int threads = 0);

}  // namespace teflow
