// SemanticFlow's mask terms (teflow/losses/instance_mask_terms.hpp) against hand-computed values
// and independent computations: the weighted Kabsch fit against Eigen's SVD on explicitly weighted
// points, the rigid term against a per-point loop over the slots, the smoothness term on a
// three-point line worked out by hand, the focal terms and the consistency term from their
// formulas in doubles, the slot labels, and the gradients that reach the flow and the masks.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/geometry/ball_query.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/losses/instance_mask_terms.hpp"

namespace teflow {
namespace {

// Weighted Kabsch of p → q with weights w, in Eigen: the textbook centred form.
std::pair<Eigen::Matrix3d, Eigen::Vector3d> EigenKabsch(const torch::Tensor& p,
                                                        const torch::Tensor& q,
                                                        const torch::Tensor& w) {
  const torch::Tensor pd = p.to(torch::kFloat64), qd = q.to(torch::kFloat64),
                      wd = w.to(torch::kFloat64);
  const auto pa = pd.accessor<double, 2>();
  const auto qa = qd.accessor<double, 2>();
  const auto wa = wd.accessor<double, 1>();
  Eigen::Vector3d pm = Eigen::Vector3d::Zero(), qm = Eigen::Vector3d::Zero();
  double sw = 0;
  for (int64_t i = 0; i < p.size(0); ++i) {
    pm += wa[i] * Eigen::Vector3d(pa[i][0], pa[i][1], pa[i][2]);
    qm += wa[i] * Eigen::Vector3d(qa[i][0], qa[i][1], qa[i][2]);
    sw += wa[i];
  }
  pm /= sw;
  qm /= sw;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (int64_t i = 0; i < p.size(0); ++i)
    s += wa[i] * (Eigen::Vector3d(pa[i][0], pa[i][1], pa[i][2]) - pm) *
         (Eigen::Vector3d(qa[i][0], qa[i][1], qa[i][2]) - qm).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  return {r, qm - r * pm};
}

torch::Tensor RotationZ(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return torch::tensor({{c, -s, 0.0}, {s, c, 0.0}, {0.0, 0.0, 1.0}}, torch::kFloat64);
}

TEST(InstanceMaskTerms, WeightedKabschEqualsEigenOnWeightedPointsAndRecoversARigidMotion) {
  torch::manual_seed(1);
  const int64_t n = 60;
  const torch::Tensor p = torch::randn({n, 3}) * 4;
  // Two objects: rows < 30 rotate 0.3 rad about z and move (1, 2, 0); the rest move (−1, 0, 0.5).
  const torch::Tensor a = p.slice(0, 0, 30).to(torch::kFloat64).mm(RotationZ(0.3).t()) +
                          torch::tensor({1.0, 2.0, 0.0}, torch::kFloat64);
  const torch::Tensor b =
      p.slice(0, 30).to(torch::kFloat64) + torch::tensor({-1.0, 0.0, 0.5}, torch::kFloat64);
  const torch::Tensor q =
      (torch::cat({a, b}) + torch::randn({n, 3}, torch::kFloat64) * 0.01).to(torch::kFloat32);
  torch::Tensor w = torch::zeros({n, 3});
  w.slice(0, 0, 30).select(1, 0).fill_(1.0);
  w.slice(0, 30).select(1, 1).fill_(1.0);
  w.select(1, 2).copy_(torch::rand({n}));  // soft weights over both objects
  const auto [r, t] = WeightedKabsch(p, q, w);
  ASSERT_EQ(r.sizes(), (std::vector<int64_t>{3, 3, 3}));
  for (int64_t k = 0; k < 3; ++k) {
    const auto [re, te] = EigenKabsch(p, q, w.select(1, k));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(t[k][i].item<double>(), te(i), 1e-6) << k;
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(r[k][i][j].item<double>(), re(i, j), 1e-8) << k;
    }
    EXPECT_NEAR(torch::linalg_det(r[k]).item<double>(), 1.0, 1e-9);
  }
  EXPECT_TRUE(torch::allclose(r[0], RotationZ(0.3), 0, 2e-3));
  EXPECT_TRUE(torch::allclose(r[1], torch::eye(3, torch::kFloat64), 0, 2e-3));
  EXPECT_NEAR(t[1][0].item<double>(), -1.0, 1e-2);
  // A column of zero weight: the identity (the reference's fallback).
  const auto [r0, t0] = WeightedKabsch(p, q, torch::zeros({n, 1}));
  EXPECT_TRUE(r0[0].equal(torch::eye(3, torch::kFloat64)));
  EXPECT_EQ(t0.abs().max().item<double>(), 0.0);
}

TEST(InstanceMaskTerms, RigidTermEqualsALoopOverSlotsAndIsZeroForRigidFlow) {
  torch::manual_seed(2);
  const int64_t n = 40, k = 4;
  const torch::Tensor p = torch::randn({n, 3}) * 3;
  const torch::Tensor f = (torch::randn({n, 3}) * 0.3).requires_grad_(true);
  const torch::Tensor logits = torch::randn({n, k}).requires_grad_(true);
  const torch::Tensor m = torch::softmax(logits, 1);
  const torch::Tensor value = RigidMaskTerm(p, f, m);
  // The loop: every point, every slot's Eigen fit.
  std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> fits;
  for (int64_t s = 0; s < k; ++s)
    fits.push_back(EigenKabsch(p, (p + f).detach(), m.detach().select(1, s)));
  double sum = 0;
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::Vector3d pi(
        p[i][0].item<double>(), p[i][1].item<double>(), p[i][2].item<double>());
    Eigen::Vector3d blend = Eigen::Vector3d::Zero();
    for (int64_t s = 0; s < k; ++s)
      blend += m[i][s].item<double>() * (fits[static_cast<std::size_t>(s)].first * pi +
                                         fits[static_cast<std::size_t>(s)].second);
    const torch::Tensor target = (p[i] + f[i]).detach().to(torch::kFloat64);
    sum +=
        (blend - Eigen::Vector3d(
                     target[0].item<double>(), target[1].item<double>(), target[2].item<double>()))
            .norm();
  }
  EXPECT_NEAR(value.item<double>(), sum / n, 1e-5);
  // Gradients reach both the flow and the masks (the fits are constants).
  value.backward();
  EXPECT_GT(f.grad().abs().max().item<double>(), 0.0);
  EXPECT_GT(logits.grad().abs().max().item<double>(), 0.0);
  // One-hot masks and a rigid motion per slot: exactly explained, 0.
  torch::Tensor hard = torch::zeros({n, 2});
  hard.slice(0, 0, 20).select(1, 0).fill_(1.0);
  hard.slice(0, 20).select(1, 1).fill_(1.0);
  const torch::Tensor rigid =
      torch::cat({(p.slice(0, 0, 20).to(torch::kFloat64).mm(RotationZ(0.2).t()) - p.slice(0, 0, 20))
                      .to(torch::kFloat32),
                  torch::tensor({0.5f, 0.f, 0.f}).expand({20, 3})});
  EXPECT_NEAR(RigidMaskTerm(p, rigid, hard).item<double>(), 0.0, 1e-5);
  EXPECT_EQ(RigidMaskTerm(torch::zeros({0, 3}), torch::zeros({0, 3}), torch::zeros({0, 2}))
                .item<double>(),
            0.0);
}

TEST(InstanceMaskTerms, SmoothnessOnAThreePointLineByHand) {
  // x = 0, 0.5, 3; masks [1, 0], [0, 1], [1, 0].
  const torch::Tensor p = torch::tensor({{0.f, 0.f, 0.f}, {0.5f, 0.f, 0.f}, {3.f, 0.f, 0.f}});
  const torch::Tensor m = torch::tensor({{1.f, 0.f}, {0.f, 1.f}, {1.f, 0.f}});
  // kNN (k = 3, 1 m; farther neighbours become the point itself): rows 0 and 1 each see the other
  // once (L1 2) among 3 neighbours, row 2 only itself: (2/3 + 2/3 + 0) / 3 = 4/9.
  // Ball (2 m, the first 64 in index order, padded with the first found): row 0 finds {0, 1}
  // then 62 × 0: 2/64; row 1 finds {0, 1} then 62 × 0 — 63 entries of row 0 (L1 2): 126/64;
  // row 2 finds only itself: 0. Mean 128/192 = 2/3. Total 3 · 4/9 + 2/3 = 2.
  EXPECT_NEAR(MaskSmoothnessTerm(p, m).item<double>(), 2.0, 1e-6);
  MaskSmoothnessOptions knn_only;
  knn_only.ball_weight = 0;
  knn_only.knn_weight = 1;
  EXPECT_NEAR(MaskSmoothnessTerm(p, m, knn_only).item<double>(), 4.0 / 9.0, 1e-6);
  // max_points 2 keeps rows 0 and 1 (evenly spaced: floor(0 · 3/2), floor(1 · 3/2)).
  EXPECT_TRUE(EvenlySpacedRows(3, 2).equal(torch::tensor({0, 1}, torch::kInt64)));
  EXPECT_TRUE(EvenlySpacedRows(10, 4).equal(torch::tensor({0, 2, 5, 7}, torch::kInt64)));
  EXPECT_EQ(EvenlySpacedRows(3, 8).numel(), 3);
}

TEST(InstanceMaskTerms, SmoothnessAndItsGradientEqualTheGatheredFormulaOnARandomCloud) {
  // The term's fused pair sums against the reference's formula written with gathers: the kNN
  // table with far neighbours replaced by the nearest, the ball table, mean L1 over each.
  torch::manual_seed(4);
  const int64_t n = 500;
  const torch::Tensor p = torch::rand({n, 3}) * torch::tensor({8.f, 8.f, 1.f});
  const torch::Tensor logits = torch::randn({n, 6}).requires_grad_(true);
  const torch::Tensor m = torch::softmax(logits, 1);
  MaskSmoothnessOptions o;
  const torch::Tensor fused = MaskSmoothnessTerm(p, m, o);
  const torch::Tensor g_fused =
      torch::autograd::grad({fused}, {logits}, {}, /*retain_graph=*/true)[0];
  const KnnResult knn = BruteForceNearest(p, p, 32);
  const torch::Tensor knn_idx = torch::where(
      knn.dist2 > 1.0, knn.index.select(1, 0).unsqueeze(1).expand_as(knn.index), knn.index);
  const torch::Tensor ball_idx = BallQuery(p, p, 2.0, 64);
  auto gathered = [&](const torch::Tensor& idx) {
    const torch::Tensor nn = m.index_select(0, idx.reshape({-1})).view({n, idx.size(1), -1});
    return (m.unsqueeze(1) - nn).abs().sum(2).mean();
  };
  const torch::Tensor direct = 3 * gathered(knn_idx) + gathered(ball_idx);
  const torch::Tensor g_direct = torch::autograd::grad({direct}, {logits})[0];
  EXPECT_NEAR(fused.item<double>(), direct.item<double>(), 1e-5);
  EXPECT_TRUE(torch::allclose(g_fused, g_direct, 1e-4, 1e-6))
      << (g_fused - g_direct).abs().max().item<double>();
}

TEST(InstanceMaskTerms, FocalTermsFromTheirFormulas) {
  const torch::Tensor m = torch::tensor({{0.7f, 0.2f, 0.1f}, {0.1f, 0.6f, 0.3f}});
  const torch::Tensor labels = torch::tensor({0, 2}, torch::kInt64);
  auto softmax = [](std::vector<double> x, int c) {
    double z = 0;
    for (double v : x) z += std::exp(v);
    return std::exp(x[static_cast<std::size_t>(c)]) / z;
  };
  const std::vector<std::vector<double>> rows = {{0.7, 0.2, 0.1}, {0.1, 0.6, 0.3}};
  double mask = 0, bf = 0;
  for (int i = 0; i < 2; ++i) {
    const double ce = -std::log(softmax(rows[static_cast<std::size_t>(i)], i == 0 ? 0 : 2));
    mask += std::pow(1 - std::exp(-ce), 2) * ce / 2;
    const double b = softmax(rows[static_cast<std::size_t>(i)], 0);
    const double bce = i == 0 ? -std::log(b) : -std::log(1 - b);  // label 0: background
    bf += std::pow(1 - std::exp(-bce), 2) * bce / 2;
  }
  EXPECT_NEAR(MaskFocalTerm(m, labels).item<double>(), mask, 1e-6);
  EXPECT_NEAR(BackgroundFocalTerm(m, labels).item<double>(), bf, 1e-6);
}

TEST(InstanceMaskTerms, ConsistencyOverFarForegroundPairs) {
  // A, B, D are foreground (argmax ≠ 0), C background; every foreground pair is > 6 m apart.
  const torch::Tensor p =
      torch::tensor({{0.f, 0.f, 0.f}, {10.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {20.f, 0.f, 0.f}});
  const torch::Tensor m =
      torch::tensor({{0.1f, 0.9f, 0.f}, {0.2f, 0.8f, 0.f}, {0.9f, 0.1f, 0.f}, {0.1f, 0.f, 0.9f}});
  auto cos = [](std::vector<double> a, std::vector<double> b) {
    double ab = 0, aa = 0, bb = 0;
    for (int i = 0; i < 3; ++i) {
      ab += a[static_cast<std::size_t>(i)] * b[static_cast<std::size_t>(i)];
      aa += a[static_cast<std::size_t>(i)] * a[static_cast<std::size_t>(i)];
      bb += b[static_cast<std::size_t>(i)] * b[static_cast<std::size_t>(i)];
    }
    return ab / std::sqrt(aa * bb);
  };
  const std::vector<double> a{0.1, 0.9, 0}, b{0.2, 0.8, 0}, d{0.1, 0, 0.9};
  const double expected = (cos(a, b) + cos(a, d) + cos(b, d)) / 3;  // each ordered pair twice
  EXPECT_NEAR(ForegroundConsistencyTerm(p, m).item<double>(), expected, 1e-6);
  // No pair far enough, or no foreground point: the constant 1.
  EXPECT_EQ(ForegroundConsistencyTerm(p, m, 1024, 30.0).item<double>(), 1.0);
  EXPECT_EQ(
      ForegroundConsistencyTerm(p, torch::tensor({{1.f, 0.f}, {1.f, 0.f}, {1.f, 0.f}, {1.f, 0.f}}))
          .item<double>(),
      1.0);
}

TEST(InstanceMaskTerms, SlotLabelsAreTheDynamicClustersBelowTheSlotCount) {
  Window w;
  w.points = torch::zeros({5, 3});
  w.dynamic = torch::tensor({true, true, false, true, true});
  w.cluster = torch::tensor({1, 3, 2, 0, 9}, torch::kInt64);
  EXPECT_TRUE(InstanceSlotLabels(w, 8).equal(torch::tensor({1, 3, 0, 0, 0}, torch::kInt64)));
  EXPECT_TRUE(InstanceSlotLabels(w, 10).equal(torch::tensor({1, 3, 0, 0, 9}, torch::kInt64)));
  w.cluster = torch::Tensor();
  EXPECT_EQ(InstanceSlotLabels(w, 8).abs().sum().item<int64_t>(), 0);
  EXPECT_THROW(RigidMaskTerm(torch::zeros({3, 3}), torch::zeros({3, 3}), torch::zeros({2, 4})),
               ShapeError);
}

}  // namespace
}  // namespace teflow
