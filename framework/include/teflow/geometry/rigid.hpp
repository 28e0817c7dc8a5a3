// teflow/geometry/rigid.hpp — rigid transforms of point clouds, the reference's way.
//
// Poses are [4, 4] float64 tensors on the CPU, mapping a frame's coordinates to world (ego->world
// for scenes). Relative transforms are formed in double with the analytic inverse [Rᵀ | −Rᵀt] and
// cast to float32 only when applied to points (OpenSceneFlow's cal_pose0to1), so that long scenes
// far from the world origin do not lose centimetres to float32.
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

/// Inverse of a rigid [4, 4] float64 transform: [Rᵀ | −Rᵀt].
TEFLOW_API torch::Tensor RigidInverse(const torch::Tensor& pose);

/// The transform taking coordinates of the frame with pose `from` to the frame with pose `to`:
/// inverse(to) · from, in float64. Both are [4, 4] float64.
TEFLOW_API torch::Tensor RelativePose(const torch::Tensor& from, const torch::Tensor& to);

/// p' = p·Rᵀ + t for `points` [N, 3] float32 and `transform` [4, 4] (any float dtype; cast to
/// float32). Returns [N, 3] float32.
TEFLOW_API torch::Tensor TransformPoints(const torch::Tensor& points,
                                         const torch::Tensor& transform);

/// The rigid ego-motion ("pose") flow of `points` [N, 3] float32 of a frame with pose `pose`
/// towards the frame with pose `next_pose`: TransformPoints(points, RelativePose(pose, next_pose))
/// − points, OpenSceneFlow's cal_pose0to1 on the stored points. [N, 3] float32.
TEFLOW_API torch::Tensor PoseFlow(const torch::Tensor& points,
                                  const torch::Tensor& pose,
                                  const torch::Tensor& next_pose);

/// Throws ShapeError unless `pose` is a [4, 4] float64 tensor whose last row is (0, 0, 0, 1) and
/// whose rotation is orthonormal to `tolerance`. `what` names it in the message.
TEFLOW_API void CheckRigid(const torch::Tensor& pose,
                           const std::string& what,
                           double tolerance = 1e-4);

}  // namespace teflow
