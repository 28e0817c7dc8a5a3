// teflow/geometry/voxel.hpp — voxel hashing: integer voxel coordinates to rows, and points to
// voxels.
//
// VoxelIndex maps integer coordinate rows ([V, 3] x, y, z or [V, 4] batch, x, y, z; int32/int64)
// to their row number with an open-addressing hash table (linear probing, splitmix64 of the
// packed key), for the rulebooks of sparse convolutions and for voxel maps. Packed keys: 21 bits
// per axis for 3-D (each coordinate in [-2^20, 2^20)); 10 bits of batch (0..1023) and 18 bits per
// axis (each in [-2^17, 2^17)) for 4-D. Coordinates outside that range are a ShapeError naming
// the row and value.
//
// Voxelize puts points into cubes of `voxel_size` metres anchored at `origin`:
//   coord = floor((p − origin) / voxel_size)   (per axis, in float64)
// and returns the distinct voxels in order of first appearance, each point's voxel row and the
// point count per voxel. With `grid` set, voxels outside [0, grid) on some axis are dropped
// (point_voxel = −1), as a fixed-size network grid does.
#pragma once

#include <torch/types.h>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API VoxelIndex {
 public:
  VoxelIndex() = default;
  /// Index the rows of `coords` [V, 3|4] integer. Duplicate rows keep the first row's number.
  explicit VoxelIndex(const torch::Tensor& coords);

  /// Row of each coordinate row of `queries` [M, D] (same D), −1 where absent. [M] int64.
  torch::Tensor Lookup(const torch::Tensor& queries) const;
  /// Room for `keys` keys without growing (the table never shrinks).
  void Reserve(int64_t keys);
  /// Insert one packed key; returns its row (the existing one, or `row` if new).
  int64_t Insert(int64_t key, int64_t row);
  /// Row of one packed key, −1 if absent.
  int64_t Find(int64_t key) const;
  int64_t size() const { return size_; }
  int dims() const { return dims_; }

  /// Packed key of every row of `coords` [N, 3|4] integer: [N] int64, non-negative.
  static torch::Tensor Pack(const torch::Tensor& coords);

 private:
  void Grow();
  std::vector<int64_t> keys_;  ///< −1 = empty slot
  std::vector<int64_t> rows_;
  int64_t size_ = 0;
  int dims_ = 0;
};

struct TEFLOW_API Voxelization {
  torch::Tensor coords;       ///< [V, 3] int32 voxel coordinates, first-appearance order
  torch::Tensor point_voxel;  ///< [N] int64 row in `coords` of each point, −1 if dropped
  torch::Tensor counts;       ///< [V] int64 points per voxel
};

/// points: [N, 3] float32/float64 (non-finite points are dropped with −1). `grid`: optional
/// number of voxels per axis.
TEFLOW_API Voxelization Voxelize(const torch::Tensor& points,
                                 const std::array<double, 3>& voxel_size,
                                 const std::array<double, 3>& origin = {0.0, 0.0, 0.0},
                                 const std::optional<std::array<int64_t, 3>>& grid = std::nullopt);

}  // namespace teflow
