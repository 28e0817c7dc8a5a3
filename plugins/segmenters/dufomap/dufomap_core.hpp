// dufomap_core.hpp — the DUFOMap algorithm (Duberg et al., RA-L 2024) over a sparse voxel map,
// from reference/labels-dufomap-hdbscan.md §1:
//
// Per scan (points P in world coordinates, sensor origin o), with voxel size v:
//   goals  G = the centres of the distinct voxels hit by P ("center" down-sampling);
//   hits   H = for each goal g, the voxels a DDA (Amanatides–Woo) traverses from g − d_s·(g − o)/‖g
//   − o‖
//              to g, g's voxel included (the sensor-noise margin d_s);
//   free   F = for each goal, the voxels a DDA traverses from o towards g, up to and including the
//              first voxel in H (rays do not pass through hits); with
//              `inflate_unknown_compensation` the ray goes on for d_p more voxels;
//   void   V = { x ∉ H : the (2·d_p + 1)³ cube around x lies in F }  — F eroded d_p times by the
//              3×3×3 cube (separable, word-parallel), minus H;
//   the map's seen-free set |= V (sticky: nothing ever clears it).
// After all scans, a point is dynamic iff its voxel is seen-free. Rays are cast in parallel; each
// thread fills its own F and H, OR-merged afterwards.
#pragma once

#include <cstdint>
#include <vector>

#include "block_bitset.hpp"

namespace teflow::plugins::dufo {

struct DufoMapParams {
  double resolution = 0.15;        ///< v, metres
  double inflate_hits_dist = 0.2;  ///< d_s, metres
  int inflate_unknown = 1;         ///< d_p, voxels (0..4)
  bool inflate_unknown_compensation = true;
  bool ray_passthrough_hits = false;
  int threads = 1;
};

struct ScanTiming {
  double hits_ms = 0, rays_ms = 0, void_ms = 0;
};

class DufoMap {
 public:
  explicit DufoMap(const DufoMapParams& params) : p_(params) {}

  /// Integrate one scan: `xyz` n rows of 3 doubles in world coordinates, `origin` 3 doubles.
  ScanTiming Integrate(const double* xyz, int64_t n, const double* origin);
  /// dynamic[i] = 1 iff point i's voxel has been seen free (xyz in world coordinates).
  void Segment(const double* xyz, int64_t n, uint8_t* dynamic) const;

  int64_t VoxelOf(double c) const;

 private:
  DufoMapParams p_;
  BlockBitset seen_free_;
};

/// F eroded by the (2·radius + 1)³ cube: voxels whose whole cube lies in `set`.
BlockBitset Erode(const BlockBitset& set, int radius);

}  // namespace teflow::plugins::dufo
