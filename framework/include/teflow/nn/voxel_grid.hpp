// teflow/nn/voxel_grid.hpp — the fixed voxel grid of a network (reference §0.3): cubes of
// `voxel_size` metres over `point_cloud_range` = [x_min, y_min, z_min, x_max, y_max, z_max] in
// frame t+1's coordinates; shape = round((max − min) / voxel_size) per axis (512 × 512 × 40 for
// TeFlow's 0.15 m over ±38.4 m × [−3, 3] m). A point's voxel is floor((p − min) / voxel_size),
// kept iff it is inside [0, shape) on every axis.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

struct TEFLOW_API VoxelGrid {
  std::array<double, 3> voxel_size{};
  std::array<double, 3> min{};
  std::array<double, 3> max{};
  std::array<int64_t, 3> shape{};

  /// From the option values; ConfigError naming `owner` (e.g. "backbone/deltaflow") and the key
  /// when a size is not positive, the range is not 6 increasing pairs, or an extent is not a
  /// whole number of voxels (within 1e-6).
  static VoxelGrid FromOptions(const std::vector<double>& voxel_size,
                               const std::vector<double>& range,
                               const std::string& owner);
  std::vector<int64_t> Shape() const { return {shape[0], shape[1], shape[2]}; }
  /// ConfigError naming `owner` and the axis when shape[a] < least[a]; `why` says what needs them
  /// (e.g. "four stride-2 levels").
  void RequireAtLeast(const std::array<int64_t, 3>& least,
                      const std::string& owner,
                      const std::string& why) const;
};

}  // namespace teflow::sparse
