// point_to_point_icp.cpp — see point_to_point_icp.hpp.
#include "point_to_point_icp.hpp"

#include <torch/torch.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "teflow/geometry/knn.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow::plugins::icpflow {

Eigen::Matrix4d WeightedRigidFit(const torch::Tensor& x,
                                 const torch::Tensor& y,
                                 const torch::Tensor& weight) {
  const auto xa = x.accessor<float, 2>();
  const auto ya = y.accessor<float, 2>();
  const auto wa = weight.accessor<float, 1>();
  double total = 0.0;
  Eigen::Vector3d x_mean = Eigen::Vector3d::Zero(), y_mean = Eigen::Vector3d::Zero();
  for (int64_t i = 0; i < x.size(0); ++i) {
    total += wa[i];
    x_mean += wa[i] * Eigen::Vector3d(xa[i][0], xa[i][1], xa[i][2]);
    y_mean += wa[i] * Eigen::Vector3d(ya[i][0], ya[i][1], ya[i][2]);
  }
  Eigen::Matrix4d fit = Eigen::Matrix4d::Identity();
  if (!(total > 0.0)) return fit;
  x_mean /= total;
  y_mean /= total;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (int64_t i = 0; i < x.size(0); ++i) {
    if (wa[i] == 0.0f) continue;
    const Eigen::Vector3d xc = Eigen::Vector3d(xa[i][0], xa[i][1], xa[i][2]) - x_mean;
    const Eigen::Vector3d yc = Eigen::Vector3d(ya[i][0], ya[i][1], ya[i][2]) - y_mean;
    covariance += wa[i] * xc * yc.transpose();
  }
  covariance /= total;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d rotation = svd.matrixV() * reflection * svd.matrixU().transpose();
  fit.topLeftCorner<3, 3>() = rotation;
  fit.topRightCorner<3, 1>() = y_mean - rotation * x_mean;
  return fit;
}

torch::Tensor Transformed(const torch::Tensor& points, const Eigen::Matrix4d& transform) {
  torch::Tensor t = torch::empty({4, 4}, torch::kFloat64);
  auto a = t.accessor<double, 2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[r][c] = transform(r, c);
  return TransformPoints(points, t);
}

IcpOutcome PointToPointIcp(const torch::Tensor& src,
                           const torch::Tensor& dst,
                           const KdTree& dst_tree,
                           const Eigen::Matrix4d& init,
                           double max_distance,
                           int64_t max_iterations,
                           double relative_rmse) {
  IcpOutcome outcome;
  const torch::Tensor start = Transformed(src, init);
  if (src.size(0) == 0 || dst.size(0) == 0) {
    outcome.transform = init;
    return outcome;
  }
  Eigen::Matrix4d fit = Eigen::Matrix4d::Identity();
  torch::Tensor current = start;
  double previous = -1.0;
  const auto limit2 = static_cast<float>(max_distance * max_distance);
  for (int64_t it = 0; it < max_iterations; ++it) {
    outcome.iterations = it + 1;
    const KnnResult nearest = dst_tree.Query(current, 1, 1);
    const torch::Tensor matched = dst.index_select(0, nearest.index.select(1, 0));
    const torch::Tensor weight = nearest.dist2.select(1, 0).le(limit2).to(torch::kFloat32);
    const double used = weight.sum().item<double>();
    if (used == 0.0) {
      fit = Eigen::Matrix4d::Identity();
      break;
    }
    fit = WeightedRigidFit(start, matched, weight);
    current = Transformed(start, fit);
    const double rmse =
        std::sqrt(((current - matched).pow(2).sum(1) * weight).sum().item<double>() / used);
    if (previous >= 0.0) {
      const double relative = previous > 0.0 ? (previous - rmse) / previous : 0.0;
      if (relative <= relative_rmse) break;
    }
    previous = rmse;
  }
  outcome.transform = fit * init;
  return outcome;
}

}  // namespace teflow::plugins::icpflow
