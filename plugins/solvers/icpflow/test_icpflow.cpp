// Tests of solver/icpflow: its parts against hand-computed values (the reference's histogram bins
// and cells, non-maximum suppression, the weighted Umeyama fit, ICP, the pair evaluation), and the
// plugin through the real loader on pairs with a known rigid motion.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <Eigen/Geometry>
#include <cmath>

#include "point_to_point_icp.hpp"
#include "segment_matching.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/testing/solver_testing.hpp"
#include "translation_histogram.hpp"

namespace {

using namespace teflow::plugins::icpflow;

std::shared_ptr<teflow::Solver> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  teflow::ConfigNode options = teflow::ParseYaml(yaml, "test.yaml");
  options.SetPaths("model.options");
  return teflow::Registry::Global().Create<teflow::Solver>("icpflow", options);
}

// Shapes, determinism, empty and missing frames (teflow/testing/solver_testing.hpp).
TEFLOW_SOLVER_CONFORMANCE(IcpFlow, "icpflow", "{}")

// The surface of a w × l × h box (a car-like segment), `n` points, seeded.
torch::Tensor BoxSurface(int64_t n, double w, double l, double h, uint64_t seed) {
  torch::manual_seed(seed);
  torch::Tensor p =
      torch::rand({n, 3}) *
      torch::tensor({static_cast<float>(w), static_cast<float>(l), static_cast<float>(h)});
  // Snap one coordinate of each point to a face so the points lie on the box's surface.
  const torch::Tensor axis = torch::randint(0, 3, {n});
  const torch::Tensor high = torch::rand({n}).gt(0.5);
  const float size[3] = {static_cast<float>(w), static_cast<float>(l), static_cast<float>(h)};
  for (int64_t i = 0; i < n; ++i) {
    const int64_t a = axis[i].item<int64_t>();
    p[i][a] = high[i].item<bool>() ? size[a] : 0.0f;
  }
  return p;
}

Eigen::Matrix4d Pose(double yaw_deg, double roll_deg, const Eigen::Vector3d& t) {
  const double yaw = yaw_deg * M_PI / 180.0, roll = roll_deg * M_PI / 180.0;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

TEST(IcpFlowHistogram, BinsAreTheReferenceAranges) {
  const TranslationBins bins = ReferenceBins(1.67, 0.1);
  ASSERT_EQ(bins.x.size(), 35u);
  EXPECT_FLOAT_EQ(bins.x.front(), -1.67f);
  EXPECT_NEAR(bins.x.back(), 1.73f, 1e-6);
  ASSERT_EQ(bins.z.size(), 3u);
  EXPECT_NEAR(bins.z[0], -0.1f, 1e-7);
  EXPECT_NEAR(bins.z[1], 0.0f, 1e-7);
  EXPECT_NEAR(bins.z[2], 0.1f, 1e-7);
}

// One src point at the origin; dst (0.5, 0.2, 0) counts in cell (floor(2.17/3.4·35),
// floor(1.87/3.4·35), floor(0.1/0.2·3)) = (22, 19, 1); a difference of −2 m in x or 0.15 m in z is
// outside the range.
TEST(IcpFlowHistogram, CountsEachPairwiseDifferenceInTheReferenceCell) {
  const TranslationBins bins = ReferenceBins(1.67, 0.1);
  const torch::Tensor src = torch::zeros({1, 3});
  const torch::Tensor dst =
      torch::tensor({0.5f, 0.2f, 0.0f, -2.0f, 0.0f, 0.0f, 0.5f, 0.2f, 0.15f}).view({3, 3});
  const torch::Tensor h = TranslationHistogram(src, dst, bins);
  ASSERT_EQ(h.sizes(), (std::vector<int64_t>{35, 35, 3}));
  EXPECT_EQ(h.sum().item<float>(), 1.0f);
  EXPECT_EQ(h[22][19][1].item<float>(), 1.0f);
}

// Two peaks 3 cells apart: the weaker is suppressed by the kernel-11 window; with kernel 1 both
// stand.
TEST(IcpFlowHistogram, NonMaximumSuppressionKeepsOnlyTheStrongerOfTwoNearbyPeaks) {
  const TranslationBins bins = ReferenceBins(1.67, 0.1);
  torch::Tensor h = torch::zeros({35, 35, 3});
  h[10][10][1] = 9.0f;
  h[13][10][1] = 5.0f;
  h[30][30][0] = 4.0f;
  const std::vector<Eigen::Vector3d> peaks = HistogramPeaks(h, bins, 2, 11);
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_NEAR(peaks[0].x(), bins.x[10], 1e-6);
  EXPECT_NEAR(peaks[1].x(), bins.x[30], 1e-6);
  EXPECT_NEAR(peaks[1].z(), bins.z[0], 1e-6);
  const std::vector<Eigen::Vector3d> unsuppressed = HistogramPeaks(h, bins, 2, 1);
  EXPECT_NEAR(unsuppressed[1].x(), bins.x[13], 1e-6);
}

// A segment moved by a planted translation: the strongest peak, and the chosen candidate, lie
// within one cell (0.1 m, the reference places a peak at its bin value, not the cell centre) of it.
TEST(IcpFlowHistogram, FindsAPlantedTranslation) {
  const torch::Tensor src = BoxSurface(400, 1.8, 4.2, 1.5, 5);
  const Eigen::Vector3d planted(0.83, -0.47, 0.04);
  const torch::Tensor dst = src + torch::tensor({0.83f, -0.47f, 0.04f});
  const TranslationBins bins = ReferenceBins(1.67, 0.1);
  const std::vector<Eigen::Vector3d> peaks =
      HistogramPeaks(TranslationHistogram(src, dst, bins), bins, 5, 11);
  ASSERT_EQ(peaks.size(), 5u);
  EXPECT_LT((peaks[0] - planted).cwiseAbs().maxCoeff(), 0.1) << peaks[0].transpose();
  const teflow::KdTree src_tree(src), dst_tree(dst);
  const Eigen::Vector3d best = BestTranslation(src, dst, src_tree, dst_tree, peaks);
  EXPECT_LT((best - planted).cwiseAbs().maxCoeff(), 0.1) << best.transpose();
}

TEST(IcpFlowRegistration, WeightedRigidFitRecoversAKnownMotionAndIgnoresZeroWeights) {
  torch::manual_seed(2);
  const torch::Tensor x = torch::randn({50, 3}) * 2.0f;
  const Eigen::Matrix4d truth = Pose(20.0, 5.0, Eigen::Vector3d(1.0, -2.0, 0.3));
  torch::Tensor y = Transformed(x, truth);
  torch::Tensor w = torch::ones({50});
  y[7] += torch::tensor({30.0f, 0.0f, 0.0f});  // an outlier with weight 0
  w[7] = 0.0f;
  const Eigen::Matrix4d fit = WeightedRigidFit(x, y, w);
  EXPECT_LT((fit - truth).cwiseAbs().maxCoeff(), 1e-4) << fit;
  EXPECT_NEAR((fit.topLeftCorner<3, 3>().determinant()), 1.0, 1e-9);
  EXPECT_TRUE(WeightedRigidFit(x, y, torch::zeros({50})).isIdentity());
}

// Started from the identity, ICP closes a 3° yaw and a (4, −3, 2) cm shift of a dense box surface.
TEST(IcpFlowRegistration, PointToPointIcpConvergesFromANearbyStart) {
  const torch::Tensor src = BoxSurface(1500, 1.8, 4.2, 1.5, 7);
  const Eigen::Matrix4d truth = Pose(3.0, 0.0, Eigen::Vector3d(0.04, -0.03, 0.02));
  const torch::Tensor dst = Transformed(src, truth);
  const teflow::KdTree tree(dst);
  const IcpOutcome icp =
      PointToPointIcp(src, dst, tree, Eigen::Matrix4d::Identity(), 0.1, 100, 1e-6);
  EXPECT_GT(icp.iterations, 1);
  EXPECT_LT((Transformed(src, icp.transform) - dst).norm(2, 1).max().item<double>(), 0.01);
}

// RegisterSegments: histogram start then ICP recover a 1.1 m move with 4° of yaw, also when the
// larger segment is the source (it is registered the other way round and inverted).
TEST(IcpFlowRegistration, RegisterSegmentsRecoversAMovedCarEitherWayRound) {
  const torch::Tensor src = BoxSurface(1200, 1.8, 4.2, 1.5, 9);
  const Eigen::Matrix4d truth = Pose(4.0, 0.0, Eigen::Vector3d(1.0, 0.45, 0.0));
  const torch::Tensor dst = Transformed(src, truth);
  MatchingParams params;
  const SegmentRegistration r = RegisterSegments(src, dst.slice(0, 0, 900), params);
  EXPECT_LT((Transformed(src, r.transform) - dst).norm(2, 1).mean().item<double>(), 0.03);
  const SegmentRegistration back = RegisterSegments(dst.slice(0, 0, 900), src, params);
  EXPECT_LT((Transformed(dst, back.transform) - src).norm(2, 1).mean().item<double>(), 0.03);
}

// EvaluatePair by hand: an exact copy is all inliers (IoU 1, error 0); moved 10 m away nothing is
// an inlier; 10° of roll is rejected by thres_rot 0.1 (9°).
TEST(IcpFlowRegistration, EvaluatePairAndAcceptanceFollowTheReferenceThresholds) {
  const torch::Tensor src = BoxSurface(300, 1.8, 4.2, 1.5, 11);
  MatchingParams params;
  const PairQuality same = EvaluatePair(src, src, Eigen::Matrix4d::Identity(), 0.1);
  EXPECT_DOUBLE_EQ(same.src_iou, 1.0);
  EXPECT_DOUBLE_EQ(same.dst_iou, 1.0);
  EXPECT_DOUBLE_EQ(same.src_error, 0.0);
  EXPECT_TRUE(AcceptPair(same, params));
  const PairQuality far = EvaluatePair(src, src + 10.0f, Eigen::Matrix4d::Identity(), 0.1);
  EXPECT_EQ(far.src_iou, 0.0);
  EXPECT_FALSE(AcceptPair(far, params));
  const Eigen::Matrix4d rolled = Pose(0.0, 10.0, Eigen::Vector3d::Zero());
  const PairQuality tilted = EvaluatePair(src, Transformed(src, rolled), rolled, 0.1);
  EXPECT_NEAR(tilted.roll_deg, 10.0, 1e-6);
  EXPECT_FALSE(AcceptPair(tilted, params));
}

// A scene of one static wall and one car moving 1.2 m per frame (plus a sparse scatter): the car's
// points get its motion within 5 cm, the wall's stay at zero residual.
TEST(IcpFlow, RecoversARigidlyMovingCarAndLeavesTheStaticWall) {
  const torch::Tensor car = BoxSurface(800, 1.8, 4.2, 1.5, 13) + torch::tensor({5.0f, -3.0f, 0.2f});
  torch::manual_seed(14);
  const torch::Tensor wall = torch::rand({1500, 3}) * torch::tensor({12.0f, 0.3f, 3.0f}) +
                             torch::tensor({-6.0f, 6.0f, 0.0f});
  const Eigen::Matrix4d motion = Pose(2.0, 0.0, Eigen::Vector3d(1.2, 0.3, 0.0));
  // Rotate the car about its own centre: T = translate(c) · R · translate(−c), then move.
  const Eigen::Vector3d centre(5.9, -0.9, 0.95);
  Eigen::Matrix4d about = Eigen::Matrix4d::Identity(), back = Eigen::Matrix4d::Identity();
  about.topRightCorner<3, 1>() = centre;
  back.topRightCorner<3, 1>() = -centre;
  const Eigen::Matrix4d car_motion = about * motion * back;
  teflow::Window window;
  window.scene = "icpflow-car";
  window.points = torch::cat({wall, car});
  teflow::WindowFrame next;
  next.offset = 1;
  next.points = torch::cat({wall, Transformed(car, car_motion)});
  window.frames.push_back(next);
  const torch::Tensor truth =
      torch::cat({torch::zeros({1500, 3}), Transformed(car, car_motion) - car});
  torch::manual_seed(1);
  const teflow::SolverResult r = Make("{}")->Solve(window, {});
  ASSERT_EQ(r.flow.sizes(), (std::vector<int64_t>{2300, 3}));
  const torch::Tensor error = (r.flow - truth).norm(2, 1);
  EXPECT_LT(error.slice(0, 1500).mean().item<double>(), 0.05);
  EXPECT_LT(error.slice(0, 0, 1500).max().item<double>(), 1e-4);
  EXPECT_GT(r.iterations, 0);
  // The answer does not depend on the number of threads.
  torch::manual_seed(1);
  const teflow::SolverResult single = Make("{}")->Solve(window, {1});
  EXPECT_TRUE(torch::equal(single.flow, r.flow));
}

// Two stages by hand-given labels: the wall keeps label 0 in both frames (stage 1, identity); the
// car is 1 at t and 2 at t+1 (stage 2 pairs it with every remaining dst label: 2 is taken, the
// decoy box 3, 1.4 m away but of another shape, is rejected by the box-ratio check). (The
// framework's RigidPair, a Gaussian blob whose two copies overlap, is no test for ICP-Flow: the
// joint clustering splits the overlap into mixed clusters and a static answer is accepted at IoU
// 0.26, as the reference's rules allow.)
TEST(IcpFlowMatching, TwoStagesMatchTheStaticWallAndTheRelabelledCar) {
  const torch::Tensor car = BoxSurface(800, 1.8, 4.2, 1.5, 13);
  const torch::Tensor decoy =
      BoxSurface(300, 0.1, 0.1, 3.0, 17) + torch::tensor({1.0f, 1.0f, 0.0f});
  torch::manual_seed(14);
  const torch::Tensor wall = torch::rand({1500, 3}) * torch::tensor({12.0f, 0.3f, 3.0f}) +
                             torch::tensor({-6.0f, 6.0f, 0.0f});
  const Eigen::Matrix4d motion = Pose(0.0, 0.0, Eigen::Vector3d(-1.3, 0.5, 0.0));
  const torch::Tensor src = torch::cat({wall, car});
  const torch::Tensor dst = torch::cat({wall, Transformed(car, motion), decoy});
  const torch::Tensor src_labels =
      torch::cat({torch::zeros({1500}, torch::kInt64), torch::ones({800}, torch::kInt64)});
  const torch::Tensor dst_labels = torch::cat({torch::zeros({1500}, torch::kInt64),
                                               torch::full({800}, 2, torch::kInt64),
                                               torch::full({300}, 3, torch::kInt64)});
  torch::manual_seed(1);
  const MatchingOutcome out = MatchSegments(src, dst, src_labels, dst_labels, MatchingParams{}, 2);
  ASSERT_EQ(out.matches.size(), 2u);
  EXPECT_EQ(out.matches[0].stage, 1);
  EXPECT_EQ(out.matches[0].src_label, 0);
  EXPECT_LT((out.matches[0].transform - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(out.matches[1].stage, 2);
  EXPECT_EQ(out.matches[1].src_label, 1);
  EXPECT_EQ(out.matches[1].dst_label, 2);
  EXPECT_LT((out.matches[1].transform - motion).cwiseAbs().maxCoeff(), 0.01)
      << out.matches[1].transform;
  EXPECT_EQ(out.pairs_registered, 2);  // (0, 0), then (1, 2) only: (1, 3) fails the sanity check
}

TEST(IcpFlow, EmptyFrameGivesTheEgoMotionAnswerAndBadInputIsNamed) {
  teflow::testing::RigidPairCase pair =
      teflow::testing::RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  pair.window.frames[0].points = torch::zeros({0, 3});
  const teflow::SolverResult r = Make("{}")->Solve(pair.window, {});
  EXPECT_EQ(r.flow.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(r.iterations, 0);
  try {
    Make("{nms_kernel: 4}");
    ADD_FAILURE() << "nms_kernel 4 was accepted";
  } catch (const teflow::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nms_kernel"), std::string::npos) << e.what();
  }
  pair.window.frames.clear();
  EXPECT_THROW(Make("{}")->Solve(pair.window, {}), teflow::ShapeError);
}

}  // namespace
