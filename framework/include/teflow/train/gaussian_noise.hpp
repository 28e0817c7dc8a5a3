// teflow/train/gaussian_noise.hpp — clipped Gaussian noise for the jitter augmentation, fast and
// reproducible from one seed.
//
// Values v[i] = clamp(σ·z_i, −clip, clip), z_i ~ N(0, 1) by Marsaglia and Tsang's ziggurat (128
// layers, x_127 = 3.442619855899; the layer index and the 32-bit value from different bits of
// one 64-bit draw, as Doornik 2005 recommends), the 64-bit draws from xoshiro256++ (Blackman and
// Vigna). The values are split into blocks of kGaussianBlock; block k has its own generator
// seeded by splitmix64 from (seed, k), so the blocks fill in parallel and the values depend only
// on the seed, never on the thread count. (std::normal_distribution on std::mt19937_64, the
// previous generator, cost ~39 ns a value: 18 ms of the cpu step's 25 ms window.)
#pragma once

#include <cstdint>

#include "teflow/core/export.hpp"

namespace teflow {

constexpr int64_t kGaussianBlock = 4096;

/// Fills out[0, n) with clamp(sigma·z, −clip, clip) (clip ≤ 0: no clipping), z standard normal.
TEFLOW_API void FillClippedGaussian(
    float* out, int64_t n, double sigma, double clip, uint64_t seed);

}  // namespace teflow
