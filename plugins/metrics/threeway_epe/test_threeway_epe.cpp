// metric/threeway_epe on the hand-worked toy example of reference/data-and-evaluation.md §3.9.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/api/metric.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/testing/metric_testing.hpp"

namespace {

using teflow::testing::ToyMetricFrame;
using teflow::testing::ValuesByKey;

std::shared_ptr<teflow::Metric> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Metric>("threeway_epe", yaml);
}

// Keys named after the plugin, a table, Reset, and the ShapeError
// (teflow/testing/metric_testing.hpp).
TEFLOW_METRIC_CONFORMANCE(ThreewayEpe, "threeway_epe", "{}")

TEST(ThreewayEpe, ToyExampleGivesTheReferenceNumbers) {
  auto m = Make("{}");
  m->Add(ToyMetricFrame());
  auto v = ValuesByKey(*m);
  EXPECT_NEAR(v["threeway_epe.epe_bs"], 0.025, 1e-6);
  EXPECT_NEAR(v["threeway_epe.epe_fd"], 0.1, 1e-6);
  EXPECT_NEAR(v["threeway_epe.epe_fs"], 0.01, 1e-6);
  EXPECT_NEAR(v["threeway_epe.three_way"], 0.045, 1e-6);
  EXPECT_NEAR(v["threeway_epe.iou"], 2.0 / (2.0 + 1e-6), 1e-9);
  EXPECT_EQ(v["threeway_epe.frames"], 1.0);
  // Official pooling without the radius cut includes p6 as Far: FD = (0.1 + 0.1 + 0.2) / 3.
  auto official = Make("{averaging: whole_set, max_radius: 0}");
  official->Add(ToyMetricFrame());
  EXPECT_NEAR(ValuesByKey(*official)["threeway_epe.epe_fd"], 0.4 / 3.0, 1e-6);
  EXPECT_NE(m->Table().find("epe_fd"), std::string::npos);
}

TEST(ThreewayEpe, PerfectPredictionIsZeroAndEmptySubsetsFollowTheConvention) {
  teflow::MetricFrame f = ToyMetricFrame();
  f.prediction = f.gt_flow.clone();
  auto m = Make("{}");
  m->Add(f);
  auto v = ValuesByKey(*m);
  for (const char* k : {"threeway_epe.epe_bs",
                        "threeway_epe.epe_fd",
                        "threeway_epe.epe_fs",
                        "threeway_epe.angle_error"})
    EXPECT_EQ(v[k], 0.0) << k;
  EXPECT_NEAR(v["threeway_epe.accuracy_strict"], 1.0, 1e-12);
  // A frame without dynamic foreground adds 0 to the per-frame mean of EPE_FD (OpenSceneFlow);
  // pooled over the set it does not count at all.
  teflow::MetricFrame still = ToyMetricFrame();
  still.gt_flow = still.pose_flow.clone();
  still.prediction = still.pose_flow + 0.2;
  still.category = torch::zeros({7}, torch::kUInt8);
  auto per_frame = Make("{}");
  per_frame->Add(ToyMetricFrame());
  per_frame->Add(still);
  EXPECT_NEAR(ValuesByKey(*per_frame)["threeway_epe.epe_fd"], 0.05, 1e-6);
  auto pooled = Make("{averaging: whole_set}");
  pooled->Add(ToyMetricFrame());
  pooled->Add(still);
  EXPECT_NEAR(ValuesByKey(*pooled)["threeway_epe.epe_fd"], 0.1, 1e-6);
  auto empty = Make("{averaging: whole_set}");
  empty->Add(still);
  EXPECT_TRUE(std::isnan(ValuesByKey(*empty)["threeway_epe.epe_fd"]));
  pooled->Reset();
  EXPECT_EQ(ValuesByKey(*pooled)["threeway_epe.frames"], 0.0);
}

TEST(ThreewayEpe, BadFramesAndOptionsAreClearErrors) {
  teflow::MetricFrame f = ToyMetricFrame();
  f.prediction = torch::zeros({6, 3});
  EXPECT_THROW(Make("{}")->Add(f), teflow::ShapeError);
  EXPECT_THROW(Make("{averaging: pooled}"), teflow::ConfigError);
  EXPECT_THROW(Make("{dynamic_threshold: 0}"), teflow::ConfigError);
}

}  // namespace

TEST(ThreewayEpe, AngleAndAccuracyByHand) {
  // Point 0: prediction (0.1, 0, 0) against ground truth 0: lifted vectors (0.1, 0, 0, 0.1) and
  // (0, 0, 0, 0.1) are 45° apart; err 0.1 is not < 0.1 (relaxed outlier), rel = 0.1 / 1e-10.
  // Point 1: perfect, angle 0, an inlier of both.
  teflow::MetricFrame f;
  f.points = torch::tensor({{1.f, 0.f, 0.f}, {2.f, 0.f, 0.f}});
  f.pose_flow = torch::zeros({2, 3});
  f.gt_flow = torch::tensor({{0.f, 0.f, 0.f}, {0.5f, 0.f, 0.f}});
  f.prediction = torch::tensor({{0.1f, 0.f, 0.f}, {0.5f, 0.f, 0.f}});
  f.valid = torch::ones({2}, torch::kBool);
  f.category = torch::zeros({2}, torch::kUInt8);
  auto m = Make("{}");
  m->Add(f);
  auto v = ValuesByKey(*m);
  EXPECT_NEAR(v["threeway_epe.angle_error"], (M_PI / 4.0) / 2.0, 1e-6);
  EXPECT_NEAR(v["threeway_epe.accuracy_strict"], 0.5, 1e-12);
  EXPECT_NEAR(v["threeway_epe.accuracy_relax"], 0.5, 1e-12);
}
