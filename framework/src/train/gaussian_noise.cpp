// The ziggurat of gaussian_noise.hpp: tables built once (x_i, the layer edges; the acceptance
// thresholds k_i; the densities f_i = exp(−x_i²/2)), a block's values drawn from its own
// xoshiro256++ state.
#include "teflow/train/gaussian_noise.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace teflow {
namespace {

uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

struct Xoshiro256 {
  uint64_t s[4];
  explicit Xoshiro256(uint64_t seed) {
    for (uint64_t& w : s) w = SplitMix64(seed);
  }
  uint64_t operator()() {
    const uint64_t result = Rotl(s[0] + s[3], 23) + s[0];
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = Rotl(s[3], 45);
    return result;
  }
  /// Uniform in (0, 1): 53 bits, never 0.
  double Open01() { return (static_cast<double>((*this)() >> 11) + 0.5) * 0x1.0p-53; }
};

// Marsaglia and Tsang (2000), 128 layers of equal area v under exp(−x²/2), base strip to r.
struct Ziggurat {
  static constexpr double kR = 3.442619855899;
  static constexpr double kV = 9.91256303526217e-3;
  static constexpr double kM = 2147483648.0;  // 2^31
  std::array<uint32_t, 128> k{};
  std::array<double, 128> w{}, f{};
  Ziggurat() {
    double dn = kR, tn = kR;
    const double q = kV / std::exp(-0.5 * dn * dn);
    k[0] = static_cast<uint32_t>(dn / q * kM);
    k[1] = 0;
    w[0] = q / kM;
    w[127] = dn / kM;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
      k[i + 1] = static_cast<uint32_t>(dn / tn * kM);
      tn = dn;
      f[i] = std::exp(-0.5 * dn * dn);
      w[i] = dn / kM;
    }
  }

  double Draw(Xoshiro256& g) const {
    for (;;) {
      const uint64_t bits = g();
      const auto hz = static_cast<int32_t>(static_cast<uint32_t>(bits >> 32));
      const auto iz = static_cast<int>(bits & 127);
      const uint32_t magnitude =
          hz < 0 ? static_cast<uint32_t>(-static_cast<int64_t>(hz)) : static_cast<uint32_t>(hz);
      const double x = static_cast<double>(hz) * w[iz];
      if (magnitude < k[iz]) return x;  // inside the layer's rectangle: ~99 % of draws
      if (iz == 0) {                    // the tail beyond r
        double tx, ty;
        do {
          tx = -std::log(g.Open01()) / kR;
          ty = -std::log(g.Open01());
        } while (ty + ty < tx * tx);
        return hz > 0 ? kR + tx : -kR - tx;
      }
      // The wedge between the rectangle and the curve.
      if (f[iz] + g.Open01() * (f[iz - 1] - f[iz]) < std::exp(-0.5 * x * x)) return x;
    }
  }
};

const Ziggurat& Tables() {
  static const Ziggurat z;
  return z;
}

}  // namespace

void FillClippedGaussian(float* out, int64_t n, double sigma, double clip, uint64_t seed) {
  if (n <= 0) return;
  const Ziggurat& z = Tables();
  const int64_t blocks = (n + kGaussianBlock - 1) / kGaussianBlock;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      uint64_t mix = seed ^ (0xd1b54a32d192ed03ULL * static_cast<uint64_t>(b + 1));
      Xoshiro256 g(SplitMix64(mix));
      const int64_t first = b * kGaussianBlock, last = std::min(n, first + kGaussianBlock);
      for (int64_t i = first; i < last; ++i) {
        const double v = sigma * z.Draw(g);
        out[i] = static_cast<float>(clip > 0 ? std::clamp(v, -clip, clip) : v);
      }
    }
  });
}

}  // namespace teflow
