#include "teflow/geometry/rigid.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

void CheckRigid(const torch::Tensor& pose, const std::string& what, double tolerance) {
  if (!pose.defined() || pose.dim() != 2 || pose.size(0) != 4 || pose.size(1) != 4 ||
      pose.scalar_type() != torch::kFloat64) {
    throw ShapeError(what + ": a pose must be a [4, 4] float64 tensor, got " +
                     (pose.defined() ? c10::str(pose.sizes(), " ", pose.scalar_type())
                                     : std::string("undefined")));
  }
  const torch::Tensor p = pose.cpu();
  const torch::Tensor last = p[3];
  const torch::Tensor expected = torch::tensor({0.0, 0.0, 0.0, 1.0}, torch::kFloat64);
  const torch::Tensor r = p.index({torch::indexing::Slice(0, 3), torch::indexing::Slice(0, 3)});
  const double orthonormality =
      (r.matmul(r.t()) - torch::eye(3, torch::kFloat64)).abs().max().item<double>();
  if (!torch::allclose(last, expected, 0.0, tolerance) || !(orthonormality <= tolerance)) {
    throw ShapeError(what + ": not a rigid transform (last row " + c10::str(last) +
                     ", |R·Rᵀ − I| = " + std::to_string(orthonormality) + ")");
  }
}

torch::Tensor RigidInverse(const torch::Tensor& pose) {
  using torch::indexing::Slice;
  const torch::Tensor r = pose.index({Slice(0, 3), Slice(0, 3)});
  const torch::Tensor t = pose.index({Slice(0, 3), 3});
  torch::Tensor inverse = torch::eye(4, pose.options());
  inverse.index_put_({Slice(0, 3), Slice(0, 3)}, r.t());
  inverse.index_put_({Slice(0, 3), 3}, -r.t().matmul(t));
  return inverse;
}

torch::Tensor RelativePose(const torch::Tensor& from, const torch::Tensor& to) {
  return RigidInverse(to.to(torch::kFloat64)).matmul(from.to(torch::kFloat64));
}

torch::Tensor TransformPoints(const torch::Tensor& points, const torch::Tensor& transform) {
  using torch::indexing::Slice;
  const torch::Tensor t = transform.to(points.device(), torch::kFloat32);
  const torch::Tensor r = t.index({Slice(0, 3), Slice(0, 3)});
  return torch::addmm(t.index({Slice(0, 3), 3}), points, r.t());
}

torch::Tensor PoseFlow(const torch::Tensor& points,
                       const torch::Tensor& pose,
                       const torch::Tensor& next_pose) {
  return TransformPoints(points, RelativePose(pose, next_pose)) - points;
}

}  // namespace teflow
