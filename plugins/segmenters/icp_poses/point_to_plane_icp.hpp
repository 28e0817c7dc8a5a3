// point_to_plane_icp.hpp — rigid registration of one scan onto another: point-to-plane ICP solved
// with Ceres (Chen & Medioni; Low 2004 for the residual):
//
//   minimise over T = (R, t):  Σ_i ρ( n_j(i) · (R p_i + t − q_j(i)) )
//
// with q_j(i) the nearest target point of T·p_i (within max_distance), n_j its unit normal (the
// smallest-eigenvalue direction of its k nearest neighbours' covariance), ρ Ceres' Huber loss of
// scale `huber` (metres), R as an angle-axis vector. Correspondences are found again after each
// solve, `iterations` times or until the update is below 1e-4 m / 1e-5 rad. Seeded by `initial`.
#pragma once

#include <torch/types.h>

#include <Eigen/Geometry>

namespace teflow::plugins::icp {

struct IcpParams {
  double max_distance = 1.0;
  double huber = 0.1;
  int iterations = 20;
  int normal_neighbours = 10;
  int threads = 1;
};

struct IcpResult {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();  ///< source -> target coordinates
  int iterations = 0;
  int64_t correspondences = 0;  ///< in the last iteration
  double rms = 0.0;             ///< point-to-plane RMS of the last iteration (m)
};

/// source [N, 3], target [M, 3] (float32 or float64, already down-sampled).
IcpResult PointToPlaneIcp(const torch::Tensor& source,
                          const torch::Tensor& target,
                          const Eigen::Isometry3d& initial,
                          const IcpParams& params);

}  // namespace teflow::plugins::icp
