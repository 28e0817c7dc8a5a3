// The 64-bit Mersenne Twister (teflow/core/random_engine.hpp): Matsumoto and Nishimura's
// MT19937-64 with the standard library's parameters (n 312, m 156, r 31, a 0xB5026F5AA96619E9,
// the tempering of the header) and seeding rules ([rand.eng.mers]: an integer through the
// multiplier 6364136223846793005; a seed sequence's 624 32-bit words, low word first, and the
// all-zero state replaced by 2^63).
//
// The twist and the tempering are written as plain loops over the state; the AVX-512 copies below
// are the same source compiled for the wider registers (integer operations only: both copies give
// the same words).
#include "teflow/core/random_engine.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>

namespace teflow {
namespace {

constexpr int kN = Mt19937_64::kStateWords;
constexpr int kM = 156;
constexpr std::uint64_t kMatrixA = 0xB5026F5AA96619E9ULL;
constexpr std::uint64_t kUpper = 0xFFFFFFFF80000000ULL;  // the top 33 bits
constexpr std::uint64_t kLower = 0x7FFFFFFFULL;          // the low 31

inline std::uint64_t Twisted(std::uint64_t word, std::uint64_t next, std::uint64_t far) {
  const std::uint64_t x = (word & kUpper) | (next & kLower);
  return far ^ (x >> 1) ^ ((std::uint64_t{0} - (x & 1)) & kMatrixA);
}

// s[i] for every i in order; s[i + m] is an old word for i < n − m and a new one after (distance
// m = 156: a vector of 8 never reads a word it writes).
#define TEFLOW_TWIST_BODY(s)                                                             \
  for (int i = 0; i < kN - kM; ++i) s[i] = Twisted(s[i], s[i + 1], s[i + kM]);           \
  for (int i = kN - kM; i < kN - 1; ++i) s[i] = Twisted(s[i], s[i + 1], s[i + kM - kN]); \
  s[kN - 1] = Twisted(s[kN - 1], s[0], s[kM - 1])

#define TEFLOW_TEMPER_BODY(in, out, count) \
  for (std::int64_t i = 0; i < (count); ++i) (out)[i] = Mt19937_64::Temper((in)[i])

void TwistGeneric(std::uint64_t* s) { TEFLOW_TWIST_BODY(s); }
__attribute__((target("avx512f,avx512dq,avx512vl"))) void TwistAvx512(std::uint64_t* s) {
  TEFLOW_TWIST_BODY(s);
}
void TemperGeneric(const std::uint64_t* in, std::uint64_t* out, std::int64_t count) {
  TEFLOW_TEMPER_BODY(in, out, count);
}
__attribute__((target("avx512f,avx512dq,avx512vl"))) void TemperAvx512(const std::uint64_t* in,
                                                                       std::uint64_t* out,
                                                                       std::int64_t count) {
  TEFLOW_TEMPER_BODY(in, out, count);
}

bool CpuHasAvx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl");
}

std::atomic<bool> g_force_generic{false};

}  // namespace

bool RandomKernelsVectorized() {
  static const bool has = CpuHasAvx512();
  return has && !g_force_generic.load(std::memory_order_relaxed);
}

void ForceGenericRandomKernels(bool generic) { g_force_generic.store(generic); }

Mt19937_64::Mt19937_64(result_type seed) {
  state_[0] = seed;
  for (int i = 1; i < kN; ++i) {
    const std::uint64_t prev = state_[i - 1];
    state_[i] = 6364136223846793005ULL * (prev ^ (prev >> 62)) + static_cast<std::uint64_t>(i);
  }
}

Mt19937_64::Mt19937_64(std::seed_seq& seq) {
  std::uint_least32_t words[2 * kN];
  seq.generate(words, words + 2 * kN);
  bool zero = true;
  for (int i = 0; i < kN; ++i) {
    state_[i] = static_cast<std::uint64_t>(words[2 * i]) |
                (static_cast<std::uint64_t>(words[2 * i + 1]) << 32);
    if (zero) zero = i == 0 ? (state_[0] & kUpper) == 0 : state_[i] == 0;
  }
  if (zero) state_[0] = std::uint64_t{1} << 63;
}

void Mt19937_64::Regenerate() {
  if (RandomKernelsVectorized())
    TwistAvx512(state_);
  else
    TwistGeneric(state_);
  next_ = 0;
}

void Mt19937_64::Fill(result_type* out, std::int64_t count) {
  const bool wide = RandomKernelsVectorized();
  while (count > 0) {
    if (next_ >= kN) Regenerate();
    const std::int64_t take = std::min<std::int64_t>(count, kN - next_);
    if (wide)
      TemperAvx512(state_ + next_, out, take);
    else
      TemperGeneric(state_ + next_, out, take);
    next_ += static_cast<int>(take);
    out += take;
    count -= take;
  }
}

}  // namespace teflow
