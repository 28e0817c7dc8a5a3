// The jitter's Gaussian noise (teflow/train/gaussian_noise.hpp) against the standard normal:
// moments, the Kolmogorov–Smirnov distance to Φ, the tail mass beyond the ziggurat's base strip
// (r = 3.4426) and beyond 4, the clipped mass at ±clip by hand; the same values for the same seed
// on 1 and 2 threads and for any length (a value depends only on the seed and its index).
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "teflow/train/gaussian_noise.hpp"

namespace teflow {
namespace {

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

TEST(GaussianNoise, StandardNormalMomentsTailsAndDistribution) {
  const int64_t n = 2000000;
  std::vector<float> z(static_cast<std::size_t>(n));
  FillClippedGaussian(z.data(), n, 1.0, 0.0, 12345);
  double m1 = 0, m2 = 0, m4 = 0;
  int64_t beyond_r = 0, beyond_4 = 0;
  for (float v : z) {
    m1 += v;
    m2 += static_cast<double>(v) * v;
    m4 += std::pow(static_cast<double>(v), 4);
    beyond_r += std::abs(v) > 3.442619855899 ? 1 : 0;
    beyond_4 += std::abs(v) > 4.0 ? 1 : 0;
  }
  m1 /= n;
  m2 /= n;
  m4 /= n;
  // Standard errors at n = 2e6: mean 7e-4, variance 1e-3, fourth moment 7e-3.
  EXPECT_NEAR(m1, 0.0, 3e-3);
  EXPECT_NEAR(m2, 1.0, 5e-3);
  EXPECT_NEAR(m4, 3.0, 4e-2);
  // Tails: 2(1 − Φ(3.4426)) = 5.76e-4 (1,152 expected, sd 34), 2(1 − Φ(4)) = 6.33e-5 (127, sd 11).
  EXPECT_NEAR(static_cast<double>(beyond_r), 2 * (1 - Phi(3.442619855899)) * n, 150);
  EXPECT_NEAR(static_cast<double>(beyond_4), 2 * (1 - Phi(4.0)) * n, 50);
  // Kolmogorov–Smirnov: the 0.1 % critical value at n = 2e6 is 1.95/√n = 1.4e-3.
  std::sort(z.begin(), z.end());
  double ks = 0;
  for (int64_t i = 0; i < n; i += 7) {
    const double f = Phi(z[static_cast<std::size_t>(i)]);
    ks = std::max({ks,
                   std::abs(f - static_cast<double>(i) / n),
                   std::abs(f - static_cast<double>(i + 1) / n)});
  }
  EXPECT_LT(ks, 1.4e-3);
}

TEST(GaussianNoise, ClippedAtTheBoundWithTheMassByHand) {
  const int64_t n = 400000;
  std::vector<float> v(static_cast<std::size_t>(n));
  FillClippedGaussian(v.data(), n, 0.01, 0.015, 7);
  int64_t at_clip = 0;
  for (float x : v) {
    ASSERT_LE(std::abs(x), 0.015F);
    at_clip += std::abs(x) == 0.015F ? 1 : 0;
  }
  // P(|z| ≥ 1.5) = 2(1 − Φ(1.5)) = 0.1336 (sd of the share at n = 4e5: 5.4e-4).
  EXPECT_NEAR(static_cast<double>(at_clip) / n, 2 * (1 - Phi(1.5)), 3e-3);
}

TEST(GaussianNoise, TheSeedAloneSetsTheValues) {
  const int64_t n = 3 * kGaussianBlock + 17;
  std::vector<float> one(n), two(n), shorter(n - 1000), other(n);
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  FillClippedGaussian(one.data(), n, 1.0, 0.0, 99);
  at::set_num_threads(2);
  FillClippedGaussian(two.data(), n, 1.0, 0.0, 99);
  FillClippedGaussian(shorter.data(), n - 1000, 1.0, 0.0, 99);
  FillClippedGaussian(other.data(), n, 1.0, 0.0, 100);
  at::set_num_threads(threads);
  EXPECT_EQ(one, two);
  EXPECT_TRUE(std::equal(shorter.begin(), shorter.end(), one.begin()));
  int64_t same = 0;
  for (int64_t i = 0; i < n; ++i) same += one[i] == other[i] ? 1 : 0;
  EXPECT_LT(same, 10);
  // Blocks are not copies of each other.
  EXPECT_FALSE(std::equal(one.begin(), one.begin() + 100, one.begin() + kGaussianBlock));
}

}  // namespace
}  // namespace teflow
