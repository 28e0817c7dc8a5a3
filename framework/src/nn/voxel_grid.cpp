#include "teflow/nn/voxel_grid.hpp"

#include <cmath>

#include "teflow/core/error.hpp"

namespace teflow::sparse {

VoxelGrid VoxelGrid::FromOptions(const std::vector<double>& voxel_size,
                                 const std::vector<double>& range,
                                 const std::string& owner) {
  if (voxel_size.size() != 3) {
    throw ConfigError(owner + ": voxel_size needs 3 values (x, y, z metres), got " +
                      std::to_string(voxel_size.size()));
  }
  if (range.size() != 6) {
    throw ConfigError(
        owner +
        ": point_cloud_range needs 6 values [x_min, y_min, z_min, x_max, y_max, z_max], got " +
        std::to_string(range.size()));
  }
  VoxelGrid g;
  const char* axis = "xyz";
  for (int a = 0; a < 3; ++a) {
    if (!(voxel_size[a] > 0) || !std::isfinite(voxel_size[a])) {
      throw ConfigError(owner + ": voxel_size[" + std::to_string(a) + "] = " +
                        std::to_string(voxel_size[a]) + " must be a positive number of metres");
    }
    g.voxel_size[a] = voxel_size[a];
    g.min[a] = range[a];
    g.max[a] = range[a + 3];
    if (!(g.max[a] > g.min[a])) {
      throw ConfigError(owner + ": point_cloud_range " + axis[a] + " max " +
                        std::to_string(g.max[a]) + " must exceed min " + std::to_string(g.min[a]));
    }
    const double cells = (g.max[a] - g.min[a]) / g.voxel_size[a];
    g.shape[a] = static_cast<int64_t>(std::llround(cells));
    if (std::abs(cells - static_cast<double>(g.shape[a])) > 1e-6 * std::max(1.0, cells)) {
      throw ConfigError(owner + ": point_cloud_range " + axis[a] + " extent " +
                        std::to_string(g.max[a] - g.min[a]) + " m is not a whole number of " +
                        std::to_string(g.voxel_size[a]) + " m voxels");
    }
  }
  return g;
}

void VoxelGrid::RequireAtLeast(const std::array<int64_t, 3>& least,
                               const std::string& owner,
                               const std::string& why) const {
  for (int a = 0; a < 3; ++a) {
    if (shape[a] < least[a]) {
      throw ConfigError(owner + ": the grid has " + std::to_string(shape[a]) + " voxels along " +
                        "xyz"[a] + "; " + why + " need >= " + std::to_string(least[a]) +
                        " (a smaller voxel_size or a larger point_cloud_range)");
    }
  }
}

}  // namespace teflow::sparse
