#include "point_to_plane_icp.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <torch/torch.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <vector>

#include "teflow/geometry/knn.hpp"

namespace teflow::plugins::icp {
namespace {

struct PointToPlane {
  PointToPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n)
      : p_(p), q_(q), n_(n) {}
  template <class T>
  bool operator()(const T* const angle_axis, const T* const translation, T* residual) const {
    const T p[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T moved[3];
    ceres::AngleAxisRotatePoint(angle_axis, p, moved);
    residual[0] = T(n_.x()) * (moved[0] + translation[0] - T(q_.x())) +
                  T(n_.y()) * (moved[1] + translation[1] - T(q_.y())) +
                  T(n_.z()) * (moved[2] + translation[2] - T(q_.z()));
    return true;
  }
  Eigen::Vector3d p_, q_, n_;
};

// Unit normals of the target points: the smallest-eigenvalue eigenvector of the covariance of each
// point's k nearest neighbours, from `tree` over the same points. [M, 3] float64.
torch::Tensor Normals(const torch::Tensor& target, const KdTree& tree, int k, int threads) {
  const int64_t m = target.size(0);
  k = static_cast<int>(std::min<int64_t>(k, m));
  const torch::Tensor nn = tree.Query(target.to(torch::kFloat32), k, threads).index;
  const torch::Tensor neighbours =
      target.index_select(0, nn.reshape({-1})).reshape({m, k, 3});  // [M, k, 3]
  const torch::Tensor centred = neighbours - neighbours.mean(1, true);
  const torch::Tensor cov = centred.transpose(1, 2).matmul(centred);  // [M, 3, 3]
  torch::Tensor normals = torch::empty({m, 3}, torch::kFloat64);
  const auto c = cov.accessor<double, 3>();
  auto out = normals.accessor<double, 2>();
  for (int64_t i = 0; i < m; ++i) {
    Eigen::Matrix3d a;
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) a(r, s) = c[i][r][s];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);
    const Eigen::Vector3d n = solver.eigenvectors().col(0);
    for (int r = 0; r < 3; ++r) out[i][r] = n(r);
  }
  return normals;
}

}  // namespace

IcpResult PointToPlaneIcp(const torch::Tensor& source,
                          const torch::Tensor& target,
                          const Eigen::Isometry3d& initial,
                          const IcpParams& params) {
  IcpResult result;
  result.transform = initial;
  const torch::Tensor src = source.to(torch::kFloat64).contiguous(),
                      dst = target.to(torch::kFloat64).contiguous();
  if (src.size(0) < 6 || dst.size(0) < 6) return result;
  const KdTree tree(dst.to(torch::kFloat32), KnnBackend::kCompact, 0, params.threads);
  const torch::Tensor normals = Normals(dst, tree, params.normal_neighbours, params.threads);
  const auto sp = src.accessor<double, 2>();
  const auto dp = dst.accessor<double, 2>();
  const auto np = normals.accessor<double, 2>();
  const double max_d2 = params.max_distance * params.max_distance;
  for (int iteration = 0; iteration < params.iterations; ++iteration) {
    // Correspondences under the current transform.
    const Eigen::Matrix3d r0 = result.transform.rotation();
    const Eigen::Vector3d t0 = result.transform.translation();
    const torch::Tensor rotation =
        torch::from_blob(const_cast<double*>(r0.data()), {3, 3}, torch::kFloat64)
            .t();  // column-major -> R
    const torch::Tensor moved =
        src.matmul(rotation.t()) + torch::tensor({t0.x(), t0.y(), t0.z()}, torch::kFloat64);
    const KnnResult nearest = tree.Query(moved.to(torch::kFloat32), 1, params.threads);
    const auto d2 = nearest.dist2.accessor<float, 2>();
    const auto idx = nearest.index.accessor<int64_t, 2>();
    // Solve for the increment-free full transform, seeded by the current one.
    Eigen::AngleAxisd aa(r0);
    double angle_axis[3] = {
        aa.axis().x() * aa.angle(), aa.axis().y() * aa.angle(), aa.axis().z() * aa.angle()};
    double translation[3] = {t0.x(), t0.y(), t0.z()};
    ceres::Problem problem;
    int64_t used = 0;
    for (int64_t i = 0; i < src.size(0); ++i) {
      if (d2[i][0] > max_d2) continue;
      const int64_t j = idx[i][0];
      const Eigen::Vector3d p(sp[i][0], sp[i][1], sp[i][2]), q(dp[j][0], dp[j][1], dp[j][2]),
          n(np[j][0], np[j][1], np[j][2]);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointToPlane, 1, 3, 3>(new PointToPlane(p, q, n)),
          new ceres::HuberLoss(params.huber),
          angle_axis,
          translation);
      ++used;
    }
    if (used < 6) break;
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 10;
    options.num_threads = params.threads;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    const Eigen::Vector3d axis(angle_axis[0], angle_axis[1], angle_axis[2]);
    Eigen::Isometry3d next = Eigen::Isometry3d::Identity();
    if (axis.norm() > 0)
      next.linear() = Eigen::AngleAxisd(axis.norm(), axis.normalized()).toRotationMatrix();
    next.translation() = Eigen::Vector3d(translation[0], translation[1], translation[2]);
    const Eigen::Isometry3d step = result.transform.inverse() * next;
    result.transform = next;
    result.iterations = iteration + 1;
    result.correspondences = used;
    result.rms = std::sqrt(2.0 * summary.final_cost / static_cast<double>(used));
    if (step.translation().norm() < 1e-4 && Eigen::AngleAxisd(step.rotation()).angle() < 1e-5)
      break;
  }
  return result;
}

}  // namespace teflow::plugins::icp
