#include "teflow/geometry/voxel.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr int kBits3 = 21, kBits4 = 18;  // bits per spatial axis of 3-D and 4-D keys
constexpr int64_t kHalf3 = int64_t{1} << (kBits3 - 1), kHalf4 = int64_t{1} << (kBits4 - 1);

// Packed keys of in-range coordinates (callers check the range).
int64_t Key3(int64_t x, int64_t y, int64_t z) {
  return static_cast<int64_t>(static_cast<uint64_t>(x + kHalf3) << (2 * kBits3) |
                              static_cast<uint64_t>(y + kHalf3) << kBits3 |
                              static_cast<uint64_t>(z + kHalf3));
}
int64_t Key4(int64_t b, int64_t x, int64_t y, int64_t z) {
  return static_cast<int64_t>(
      static_cast<uint64_t>(b) << (3 * kBits4) | static_cast<uint64_t>(x + kHalf4) << (2 * kBits4) |
      static_cast<uint64_t>(y + kHalf4) << kBits4 | static_cast<uint64_t>(z + kHalf4));
}

int DimsOf(const torch::Tensor& coords, const char* what) {
  if (!coords.defined() || coords.dim() != 2 || (coords.size(1) != 3 && coords.size(1) != 4) ||
      !(coords.scalar_type() == torch::kInt32 || coords.scalar_type() == torch::kInt64)) {
    throw ShapeError(
        std::string("voxel index: ") + what + " must be [N, 3] or [N, 4] int32/int64, got " +
        (coords.defined() ? c10::str(coords.sizes()) + " " + c10::toString(coords.scalar_type())
                          : std::string("undefined")));
  }
  return static_cast<int>(coords.size(1));
}

}  // namespace

torch::Tensor VoxelIndex::Pack(const torch::Tensor& coords) {
  const int d = DimsOf(coords, "coords");
  const torch::Tensor c = coords.to(torch::kCPU, torch::kInt64).contiguous();
  const int64_t n = c.size(0);
  torch::Tensor out = torch::empty({n}, torch::kInt64);
  const int64_t* p = c.data_ptr<int64_t>();
  int64_t* o = out.data_ptr<int64_t>();
  const int64_t half = d == 3 ? kHalf3 : kHalf4;
  for (int64_t i = 0; i < n; ++i) {
    const int64_t* row = p + i * d;
    if (d == 4 && (row[0] < 0 || row[0] >= 1024)) {
      throw ShapeError("voxel index: row " + std::to_string(i) + " has batch index " +
                       std::to_string(row[0]) + "; 4-D keys hold batch indices 0..1023");
    }
    for (int a = d - 3; a < d; ++a) {
      if (row[a] < -half || row[a] >= half) {
        throw ShapeError("voxel index: row " + std::to_string(i) + " has coordinate " +
                         std::to_string(row[a]) + " on axis " + std::to_string(a) + "; " +
                         std::to_string(d) + "-D keys hold [" + std::to_string(-half) + ", " +
                         std::to_string(half) + ")");
      }
    }
    o[i] = d == 3 ? Key3(row[0], row[1], row[2]) : Key4(row[0], row[1], row[2], row[3]);
  }
  return out;
}

VoxelIndex::VoxelIndex(const torch::Tensor& coords) : dims_(DimsOf(coords, "coords")) {
  const torch::Tensor keys = Pack(coords);
  const int64_t n = keys.size(0);
  std::size_t capacity = 16;
  while (capacity < static_cast<std::size_t>(2 * n)) capacity <<= 1;
  keys_.assign(capacity, -1);
  rows_.assign(capacity, -1);
  const int64_t* k = keys.data_ptr<int64_t>();
  for (int64_t i = 0; i < n; ++i) Insert(k[i], i);
}

void VoxelIndex::Reserve(int64_t keys) {
  std::size_t capacity = std::max<std::size_t>(16, keys_.size());
  while (capacity < static_cast<std::size_t>(2 * keys)) capacity <<= 1;
  if (capacity == keys_.size()) return;
  std::vector<int64_t> old_keys = std::move(keys_), old_rows = std::move(rows_);
  keys_.assign(capacity, -1);
  rows_.assign(capacity, -1);
  size_ = 0;
  for (std::size_t i = 0; i < old_keys.size(); ++i)
    if (old_keys[i] >= 0) Insert(old_keys[i], old_rows[i]);
}

void VoxelIndex::Grow() {
  std::vector<int64_t> old_keys = std::move(keys_), old_rows = std::move(rows_);
  const std::size_t capacity = std::max<std::size_t>(16, old_keys.size() * 2);
  keys_.assign(capacity, -1);
  rows_.assign(capacity, -1);
  size_ = 0;
  for (std::size_t i = 0; i < old_keys.size(); ++i)
    if (old_keys[i] >= 0) Insert(old_keys[i], old_rows[i]);
}

int64_t VoxelIndex::Insert(int64_t key, int64_t row) {
  if (static_cast<std::size_t>(2 * (size_ + 1)) > keys_.size()) Grow();  // load factor <= 1/2
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t slot = SplitMix64(static_cast<uint64_t>(key)) & mask;;
       slot = (slot + 1) & mask) {
    if (keys_[slot] == key) return rows_[slot];
    if (keys_[slot] < 0) {
      keys_[slot] = key;
      rows_[slot] = row;
      ++size_;
      return row;
    }
  }
}

int64_t VoxelIndex::Find(int64_t key) const {
  if (keys_.empty()) return -1;
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t slot = SplitMix64(static_cast<uint64_t>(key)) & mask;;
       slot = (slot + 1) & mask) {
    if (keys_[slot] == key) return rows_[slot];
    if (keys_[slot] < 0) return -1;
  }
}

torch::Tensor VoxelIndex::Lookup(const torch::Tensor& queries) const {
  const int d = DimsOf(queries, "queries");
  if (dims_ != 0 && d != dims_) {
    throw ShapeError("voxel index: queries have " + std::to_string(d) + " columns, the index " +
                     std::to_string(dims_));
  }
  const torch::Tensor keys = Pack(queries);
  torch::Tensor out = torch::empty({keys.size(0)}, torch::kInt64);
  const int64_t* k = keys.data_ptr<int64_t>();
  int64_t* o = out.data_ptr<int64_t>();
  for (int64_t i = 0; i < keys.size(0); ++i) o[i] = Find(k[i]);
  return out;
}

Voxelization Voxelize(const torch::Tensor& points,
                      const std::array<double, 3>& voxel_size,
                      const std::array<double, 3>& origin,
                      const std::optional<std::array<int64_t, 3>>& grid) {
  if (!points.defined() || points.dim() != 2 || points.size(1) != 3) {
    throw ShapeError("Voxelize: points must be [N, 3], got " +
                     (points.defined() ? c10::str(points.sizes()) : std::string("undefined")));
  }
  for (int a = 0; a < 3; ++a) {
    if (!(voxel_size[a] > 0) || !std::isfinite(voxel_size[a])) {
      throw ShapeError("Voxelize: voxel_size[" + std::to_string(a) + "] = " +
                       std::to_string(voxel_size[a]) + " must be a positive number of metres");
    }
    if (grid && (*grid)[a] <= 0)
      throw ShapeError("Voxelize: grid[" + std::to_string(a) + "] must be positive");
  }
  // Coordinates in float64 of the points' values: float32 points are read as they are, any other
  // type converted to float64 first.
  const bool is_float = points.scalar_type() == torch::kFloat32;
  const torch::Tensor p =
      points.detach().to(torch::kCPU, is_float ? torch::kFloat32 : torch::kFloat64).contiguous();
  const int64_t n = p.size(0);
  const float* xyz_f = is_float ? p.data_ptr<float>() : nullptr;
  const double* xyz_d = is_float ? nullptr : p.data_ptr<double>();
  Voxelization out;
  out.point_voxel = torch::empty({n}, torch::kInt64);
  int64_t* pv = out.point_voxel.data_ptr<int64_t>();
  std::vector<int32_t> coords;
  std::vector<int64_t> counts;
  VoxelIndex index(torch::empty({0, 3}, torch::kInt32));
  index.Reserve(std::min<int64_t>(n, int64_t{1} << 18));  // at most 8 MiB; grows beyond if needed
  constexpr auto kLimit = static_cast<double>(kHalf3);    // the 3-D key range
  double upper[3];
  for (int a = 0; a < 3; ++a)
    upper[a] = grid ? std::min(static_cast<double>((*grid)[a]), kLimit) : kLimit;
  const double lower = grid ? 0.0 : -kLimit;
  for (int64_t i = 0; i < n; ++i) {
    int64_t c[3];
    bool keep = true;
    for (int a = 0; a < 3 && keep; ++a) {
      const double x = xyz_f != nullptr ? static_cast<double>(xyz_f[i * 3 + a]) : xyz_d[i * 3 + a];
      const double v = std::floor((x - origin[a]) / voxel_size[a]);
      keep = v >= lower && v < upper[a];  // false for NaN; ±Inf are outside every range
      c[a] = keep ? static_cast<int64_t>(v) : 0;
    }
    if (!keep) {
      pv[i] = -1;
      continue;
    }
    const int64_t row = index.Insert(Key3(c[0], c[1], c[2]), static_cast<int64_t>(counts.size()));
    if (row == static_cast<int64_t>(counts.size())) {
      coords.insert(
          coords.end(),
          {static_cast<int32_t>(c[0]), static_cast<int32_t>(c[1]), static_cast<int32_t>(c[2])});
      counts.push_back(0);
    }
    ++counts[row];
    pv[i] = row;
  }
  const auto v = static_cast<int64_t>(counts.size());
  out.coords = torch::from_blob(coords.data(), {v, 3}, torch::kInt32).clone();
  out.counts = torch::from_blob(counts.data(), {v}, torch::kInt64).clone();
  return out;
}

}  // namespace teflow
