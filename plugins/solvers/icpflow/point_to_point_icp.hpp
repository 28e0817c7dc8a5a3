// point_to_point_icp.hpp — ICP-Flow's registration of one segment onto another: point-to-point
// ICP in the style of pytorch3d's iterative_closest_point as the reference modified it
// (OpenSceneFlow src/models/basic/icpflow_lib.py), on the CPU with an exact k-d tree:
//
//   X0 = init · src;  T = I
//   repeat at most `max_iterations` times:
//     y_i = NN_dst(T · X0_i),  w_i = [‖T · X0_i − y_i‖² ≤ max_distance²]
//     T = WeightedRigidFit(X0, y, w)            (weighted Umeyama/Kabsch: no scale, no reflection)
//     rmse = sqrt(Σ w_i ‖T · X0_i − y_i‖² / Σ w_i)
//     stop when (rmse_prev − rmse) / rmse_prev ≤ relative_rmse (the first iteration never stops)
//   answer T · init ([4, 4] double, src → dst coordinates).
// With no correspondence within max_distance the fit is the identity (the reference's Umeyama
// of all-zero weights) and the loop stops there.
//
// WeightedRigidFit(x, y, w): the rotation R and translation t minimising Σ w_i ‖R x_i + t − y_i‖²
// (Umeyama 1991 without scale): Σ = Σ w (x − x̄)(y − ȳ)ᵀ / Σ w = U S Vᵀ, R = V diag(1, 1, det(V Uᵀ))
// Uᵀ, t = ȳ − R x̄ (the weighted means). x, y [n, 3] float32, w [n] float32 ≥ 0; identity when Σ w =
// 0.
#pragma once

#include <torch/types.h>

#include <Eigen/Core>
#include <cstdint>

namespace teflow {
class KdTree;
}

namespace teflow::plugins::icpflow {

Eigen::Matrix4d WeightedRigidFit(const torch::Tensor& x,
                                 const torch::Tensor& y,
                                 const torch::Tensor& weight);

struct IcpOutcome {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  ///< src → dst, including `init`
  int64_t iterations = 0;
};

/// `dst_tree` indexes `dst`. src, dst: [n, 3], [m, 3] float32.
IcpOutcome PointToPointIcp(const torch::Tensor& src,
                           const torch::Tensor& dst,
                           const KdTree& dst_tree,
                           const Eigen::Matrix4d& init,
                           double max_distance,
                           int64_t max_iterations,
                           double relative_rmse);

/// `points` [n, 3] float32 transformed by `transform` (p' = R p + t), float32.
torch::Tensor Transformed(const torch::Tensor& points, const Eigen::Matrix4d& transform);

}  // namespace teflow::plugins::icpflow
