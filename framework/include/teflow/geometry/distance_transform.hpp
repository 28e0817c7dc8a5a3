// teflow/geometry/distance_transform.hpp — the distance field FastNSF (Li et al., ICCV 2023)
// minimises: the Euclidean distance from every cell of a regular grid to the nearest occupied
// cell, looked up at arbitrary points by trilinear interpolation.
//
//   ExactDistanceTransform(occupied [X, Y, Z] bool, spacing s) → [X, Y, Z] float32
//     D(c) = s · min_{o occupied} ‖c − o‖₂ (cell indices), the exact Euclidean distance, computed
//     separably (Felzenszwalb & Huttenlocher 2012: the 1-D lower envelope of parabolas along x,
//     then y, then z on the squared distances; O(XYZ)). No occupied cell: +inf everywhere.
//     The reference (OpenSceneFlow's FastNSF) uses FastGeodis' raster-scan geodesic transform
//     with one iteration instead, which approximates this field; the exact one is the baseline's
//     definition, and the README of solver/fastnsf says so.
//
//   DistanceGrid::Build(points [M, 3], lower [3], upper [3], grid_factor g): FastNSF's DT class —
//     cells every 1/g m from `lower`, n_a = ceil((upper_a − lower_a)·g) + 2 per axis; a point
//     occupies the cell round((p − lower)·g).
//   DistanceGrid::Lookup(queries [N, 3]) → [N] float32, differentiable in the queries: cell
//     coordinates (q − lower)·g clipped to [0, n − 1], then trilinear interpolation
//     (torch grid_sample, align_corners), as the reference's torch_bilinear_distance.
#pragma once

#include <torch/types.h>

#include <array>
#include <cstdint>

#include "teflow/core/export.hpp"

namespace teflow {

TEFLOW_API torch::Tensor ExactDistanceTransform(const torch::Tensor& occupied, double spacing);

/// The brute-force definition (float64, every cell against every occupied cell), for tests.
TEFLOW_API torch::Tensor BruteForceDistanceTransform(const torch::Tensor& occupied, double spacing);

struct TEFLOW_API DistanceGrid {
  std::array<double, 3> lower{0.0, 0.0, 0.0};  ///< position of cell (0, 0, 0) (m)
  double grid_factor = 10.0;                   ///< cells per metre
  torch::Tensor distance;                      ///< [X, Y, Z] float32 (m)

  static DistanceGrid Build(const torch::Tensor& points,
                            const std::array<double, 3>& lower,
                            const std::array<double, 3>& upper,
                            double grid_factor);
  torch::Tensor Lookup(const torch::Tensor& queries) const;
};

}  // namespace teflow
