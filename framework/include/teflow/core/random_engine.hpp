// teflow/core/random_engine.hpp — the 64-bit Mersenne Twister of the C++ standard
// (std::mt19937_64: the same seeding from an integer or a std::seed_seq, the same outputs, in the
// same order; tested against the standard library's), with a bulk Fill that draws many outputs
// at once. The bulk path is what makes the training step's jitter noise cheap
// (teflow/core/normal_noise.hpp): the standard engine answers one number per call, here the
// state is regenerated 312 words at a time and tempered in vector registers (AVX-512 where the
// CPU has it, chosen at run time; the generic path gives the same numbers).
//
// A UniformRandomBitGenerator: every <random> distribution accepts it and, fed the same outputs,
// draws what it would from std::mt19937_64.
#pragma once

#include <cstdint>
#include <random>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API Mt19937_64 {
 public:
  using result_type = std::uint64_t;
  static constexpr int kStateWords = 312;
  static constexpr result_type default_seed = 5489u;

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }

  /// std::mt19937_64(seed)'s state.
  explicit Mt19937_64(result_type seed = default_seed);
  /// std::mt19937_64(seq)'s state (seq.generate is called once, as the standard engine does).
  explicit Mt19937_64(std::seed_seq& seq);

  result_type operator()() {
    if (next_ >= kStateWords) Regenerate();
    return Temper(state_[next_++]);
  }
  /// The next `count` outputs into out[0, count): what `count` calls of operator() return.
  void Fill(result_type* out, std::int64_t count);

  static result_type Temper(result_type y) {
    y ^= (y >> 29) & 0x5555555555555555ULL;
    y ^= (y << 17) & 0x71d67fffeda60000ULL;
    y ^= (y << 37) & 0xfff7eee000000000ULL;
    return y ^ (y >> 43);
  }

 private:
  void Regenerate();  // the twist: the next 312 words of state

  result_type state_[kStateWords];
  int next_ = kStateWords;
};

/// Whether Fill and the normal draws (teflow/core/normal_noise.hpp) run their AVX-512 path (the
/// CPU has AVX-512 F, DQ and VL, and no ForceGenericRandomKernels(true)); both paths give the same
/// numbers.
TEFLOW_API bool RandomKernelsVectorized();
/// Tests and benchmarks: true runs the generic path from now on, false the best the CPU has.
TEFLOW_API void ForceGenericRandomKernels(bool generic);

}  // namespace teflow
