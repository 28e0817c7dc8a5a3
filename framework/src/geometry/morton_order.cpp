#include "morton_order.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace teflow::detail {
namespace {

constexpr int kAxisBits = 14;                   // 2^14 cells per axis (4 km at 0.25 m)
constexpr int kIndexBits = 64 - 3 * kAxisBits;  // 22: up to 4,194,304 points share one key word

// Spreads the low 21 bits of v so that bit i lands on bit 3i.
uint64_t Spread3(uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// Least-significant-digit radix sort of 64-bit keys, 8 bits per pass.
void RadixSort(std::vector<uint64_t>& keys) {
  std::vector<uint64_t> tmp(keys.size());
  for (int shift = 0; shift < 64; shift += 8) {
    std::array<std::size_t, 257> count{};
    for (uint64_t k : keys) ++count[((k >> shift) & 0xff) + 1];
    if (count[1] == keys.size()) continue;  // every key has this digit 0: nothing moves
    for (int b = 0; b < 256; ++b) count[b + 1] += count[b];
    for (uint64_t k : keys) tmp[count[(k >> shift) & 0xff]++] = k;
    keys.swap(tmp);
  }
}

}  // namespace

torch::Tensor MortonOrder(const torch::Tensor& points, float cell) {
  const int64_t n = points.size(0);
  if (n == 0) return torch::empty({0}, torch::kInt64);
  const float* p = points.data_ptr<float>();
  float lo[3] = {p[0], p[1], p[2]};
  for (int64_t i = 1; i < n; ++i) {
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[i * 3 + d]);
  }
  auto code = [&](int64_t i, int bits) {
    const float max_cell = static_cast<float>((1 << bits) - 1);
    uint64_t key = 0;
    for (int d = 0; d < 3; ++d) {
      float v = (p[i * 3 + d] - lo[d]) / cell;
      v = v == v ? std::clamp(v, 0.0f, max_cell) : 0.0f;  // NaN -> cell 0
      key |= Spread3(static_cast<uint64_t>(v)) << d;
    }
    return key;
  };
  torch::Tensor order = torch::empty({n}, torch::kInt64);
  int64_t* out = order.data_ptr<int64_t>();
  if (n < (int64_t{1} << kIndexBits)) {
    // One 64-bit word per point: the cell code above, the row below; sorting the words sorts by
    // code with ties in row order (stable).
    std::vector<uint64_t> keys(static_cast<std::size_t>(n));
    for (int64_t i = 0; i < n; ++i)
      keys[i] = code(i, kAxisBits) << kIndexBits | static_cast<uint64_t>(i);
    RadixSort(keys);
    const uint64_t mask = (uint64_t{1} << kIndexBits) - 1;
    for (int64_t i = 0; i < n; ++i) out[i] = static_cast<int64_t>(keys[i] & mask);
    return order;
  }
  torch::Tensor codes = torch::empty({n}, torch::kInt64);
  int64_t* c = codes.data_ptr<int64_t>();
  for (int64_t i = 0; i < n; ++i) c[i] = static_cast<int64_t>(code(i, 21));  // bits 0..62
  return std::get<1>(codes.sort(/*stable=*/true, 0, false));
}

}  // namespace teflow::detail
