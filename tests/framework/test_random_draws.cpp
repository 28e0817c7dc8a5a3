// teflow::Mt19937_64 and FillClippedNormal against the standard library: the engine's outputs equal
// std::mt19937_64's for integer and seed-sequence seeds (single calls, Fill, and the two mixed,
// over several regenerations of the state); the clipped normal noise equals the loop over
// std::normal_distribution<double> bit for bit (libstdc++, whose polar method it reproduces), for
// odd and even counts, with the engine left where the standard one is; both on the AVX-512 path and
// the generic one (forced).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/normal_noise.hpp"
#include "teflow/core/random_engine.hpp"

namespace teflow {
namespace {

// Every path this CPU can run: the generic one, and the vectorised one where it has AVX-512.
std::vector<bool> GenericPaths() {
  ForceGenericRandomKernels(false);
  std::vector<bool> paths{true};
  if (RandomKernelsVectorized()) paths.push_back(false);
  return paths;
}

struct PathScope {
  explicit PathScope(bool generic) { ForceGenericRandomKernels(generic); }
  ~PathScope() { ForceGenericRandomKernels(false); }
};

TEST(RandomEngine, EqualsTheStandardEngineForIntegerSeeds) {
  for (const bool generic : GenericPaths()) {
    PathScope scope(generic);
    for (const std::uint64_t seed : {std::uint64_t{0},
                                     std::uint64_t{1},
                                     std::uint64_t{5489},
                                     std::uint64_t{0xFFFFFFFFFFFFFFFFULL}}) {
      std::mt19937_64 expected(seed);
      Mt19937_64 engine(seed);
      for (int i = 0; i < 1000; ++i)
        ASSERT_EQ(engine(), expected()) << "seed " << seed << " i " << i;
    }
    Mt19937_64 fresh;
    std::mt19937_64 standard;
    EXPECT_EQ(fresh(), standard());  // the default seed
  }
}

TEST(RandomEngine, EqualsTheStandardEngineForSeedSequencesWithFillAndSingleCallsMixed) {
  for (const bool generic : GenericPaths()) {
    PathScope scope(generic);
    std::seed_seq a{7u, 0u, 3u}, b{7u, 0u, 3u};
    std::mt19937_64 expected(a);
    Mt19937_64 engine(b);
    std::vector<std::uint64_t> got;
    // Fills across the 312-word regenerations, ending mid-state, then single calls, then more.
    for (const std::int64_t n : {std::int64_t{5},
                                 std::int64_t{307},
                                 std::int64_t{1},
                                 std::int64_t{0},
                                 std::int64_t{1000},
                                 std::int64_t{312}}) {
      got.assign(static_cast<std::size_t>(n), 0);
      engine.Fill(got.data(), n);
      for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(got[i], expected()) << "fill of " << n;
      ASSERT_EQ(engine(), expected());
    }
  }
}

TEST(RandomEngine, DrivesTheStandardDistributionsAsTheStandardEngineDoes) {
  std::mt19937_64 expected(11);
  Mt19937_64 engine(11);
  std::uniform_real_distribution<double> u1(-2.0, 3.0), u2(-2.0, 3.0);
  std::uniform_int_distribution<int> i1(0, 9), i2(0, 9);
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(u1(engine), u2(expected));
    ASSERT_EQ(i1(engine), i2(expected));
  }
}

#if defined(__GLIBCXX__)
// The loop FillClippedNormal stands for, on the standard engine and distribution.
std::vector<float> StandardNoise(std::mt19937_64& rng, double sigma, double clip, std::int64_t n) {
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<float> out(static_cast<std::size_t>(n));
  for (float& v : out) v = static_cast<float>(std::clamp(normal(rng), -clip, clip));
  return out;
}

TEST(NormalNoise, EqualsTheStandardDistributionBitForBitAndConsumesTheSameDraws) {
  for (const bool generic : GenericPaths()) {
    PathScope scope(generic);
    std::seed_seq a{1u, 2u, 3u, 4u}, b{1u, 2u, 3u, 4u};
    std::mt19937_64 standard(a);
    Mt19937_64 engine(b);
    // Odd counts drop a pair's second value; the largest spans many regenerations and blocks of
    // the parallel pass. sigma 0.5 with clip 0.6 clips often, clip 10 never.
    for (const std::int64_t n : {std::int64_t{1},
                                 std::int64_t{2},
                                 std::int64_t{3},
                                 std::int64_t{0},
                                 std::int64_t{4097},
                                 std::int64_t{60001}}) {
      for (const double clip : {0.6, 10.0}) {
        const std::vector<float> expected = StandardNoise(standard, 0.5, clip, n);
        std::vector<float> got(static_cast<std::size_t>(n), -99.0f);
        FillClippedNormal(engine, 0.5, clip, got.data(), n);
        ASSERT_EQ(std::memcmp(got.data(), expected.data(), got.size() * sizeof(float)), 0)
            << "count " << n << " clip " << clip << (generic ? " (generic)" : " (AVX-512)");
        ASSERT_EQ(engine(), standard()) << "the engine drew more or fewer uniforms, count " << n;
      }
    }
  }
}

TEST(NormalNoise, HasTheSpreadAndTheClip) {
  Mt19937_64 engine(3);
  std::vector<float> v(200000);
  FillClippedNormal(engine, 0.01, 0.025, v.data(), static_cast<std::int64_t>(v.size()));
  double sum = 0, sum2 = 0;
  for (const float x : v) {
    sum += x;
    sum2 += static_cast<double>(x) * x;
    ASSERT_LE(std::abs(x), 0.025f);
  }
  const double mean = sum / v.size(), sd = std::sqrt(sum2 / v.size() - mean * mean);
  EXPECT_NEAR(mean, 0.0, 1e-4);
  EXPECT_NEAR(sd, 0.00989, 1e-4);  // N(0, 0.01²) clipped at 2.5 sd: sd 0.9887 · 0.01
}
#endif

TEST(NormalNoise, RefusesNegativeSpreadOrClip) {
  Mt19937_64 engine;
  float v[2];
  EXPECT_THROW(FillClippedNormal(engine, -1.0, 1.0, v, 2), Error);
  EXPECT_THROW(FillClippedNormal(engine, 1.0, -1.0, v, 2), Error);
  EXPECT_THROW(FillClippedNormal(engine, std::nan(""), 1.0, v, 2), Error);
}

}  // namespace
}  // namespace teflow
