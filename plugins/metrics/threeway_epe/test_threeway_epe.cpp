// metric/threeway_epe on the hand-worked toy example of reference/data-and-evaluation.md §3.9.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <map>

#include "teflow/api/metric.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"

namespace {

std::shared_ptr<teflow::Metric> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Metric>("threeway_epe", teflow::ParseYaml(yaml, "test.yaml"));
}

std::map<std::string, double> ValuesOf(const teflow::Metric& m) {
  std::map<std::string, double> out;
  for (const auto& v : m.Values()) out[v.key] = v.value;
  return out;
}

// The toy frame: rigid = (-1, 0, 0) everywhere; residuals as in the reference table.
teflow::MetricFrame Toy() {
  teflow::MetricFrame f;
  f.scene = "toy";
  f.key = "0";
  f.points = torch::tensor({{10.f, 0.f, 0.f}, {20.f, 5.f, 0.f}, {15.f, 3.f, 0.f}, {16.f, 3.f, 0.f},
                            {8.f, -2.f, 0.f}, {40.f, 0.f, 0.f}, {12.f, 1.f, 0.f}});
  f.pose_flow = torch::tensor({-1.f, 0.f, 0.f}).repeat({7, 1});
  const torch::Tensor gt_res = torch::tensor({{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.5f, 0.f, 0.f}, {0.5f, 0.f, 0.f},
                                              {0.01f, 0.f, 0.f}, {1.0f, 0.f, 0.f}, {0.5f, 0.f, 0.f}});
  const torch::Tensor est_res = torch::tensor({{0.02f, 0.f, 0.f}, {0.f, 0.03f, 0.f}, {0.4f, 0.f, 0.f}, {0.5f, 0.1f, 0.f},
                                               {0.f, 0.f, 0.f}, {0.8f, 0.f, 0.f}, {0.f, 0.f, 0.f}});
  f.gt_flow = f.pose_flow + gt_res;
  f.prediction = f.pose_flow + est_res;
  f.category = torch::tensor({0, 0, 19, 19, 17, 19, 19}, torch::kUInt8);
  f.valid = torch::tensor({true, true, true, true, true, true, false});
  return f;
}

TEST(ThreewayEpe, ToyExampleGivesTheReferenceNumbers) {
  auto m = Make("{}");
  m->Add(Toy());
  auto v = ValuesOf(*m);
  EXPECT_NEAR(v["threeway_epe.epe_bs"], 0.025, 1e-6);
  EXPECT_NEAR(v["threeway_epe.epe_fd"], 0.1, 1e-6);
  EXPECT_NEAR(v["threeway_epe.epe_fs"], 0.01, 1e-6);
  EXPECT_NEAR(v["threeway_epe.three_way"], 0.045, 1e-6);
  EXPECT_NEAR(v["threeway_epe.iou"], 2.0 / (2.0 + 1e-6), 1e-9);
  EXPECT_EQ(v["threeway_epe.frames"], 1.0);
  // Official pooling without the radius cut includes p6 as Far: FD = (0.1 + 0.1 + 0.2) / 3.
  auto official = Make("{averaging: whole_set, max_radius: 0}");
  official->Add(Toy());
  EXPECT_NEAR(ValuesOf(*official)["threeway_epe.epe_fd"], 0.4 / 3.0, 1e-6);
  EXPECT_NE(m->Table().find("epe_fd"), std::string::npos);
}

TEST(ThreewayEpe, PerfectPredictionIsZeroAndEmptySubsetsFollowTheConvention) {
  teflow::MetricFrame f = Toy();
  f.prediction = f.gt_flow.clone();
  auto m = Make("{}");
  m->Add(f);
  auto v = ValuesOf(*m);
  for (const char* k : {"threeway_epe.epe_bs", "threeway_epe.epe_fd", "threeway_epe.epe_fs", "threeway_epe.angle_error"})
    EXPECT_NEAR(v[k], 0.0, 1e-7) << k;
  EXPECT_NEAR(v["threeway_epe.accuracy_strict"], 1.0, 1e-12);
  // A frame without dynamic foreground adds 0 to the per-frame mean of EPE_FD (OpenSceneFlow);
  // pooled over the set it does not count at all.
  teflow::MetricFrame still = Toy();
  still.gt_flow = still.pose_flow.clone();
  still.prediction = still.pose_flow + 0.2;
  still.category = torch::zeros({7}, torch::kUInt8);
  auto per_frame = Make("{}");
  per_frame->Add(Toy());
  per_frame->Add(still);
  EXPECT_NEAR(ValuesOf(*per_frame)["threeway_epe.epe_fd"], 0.05, 1e-6);
  auto pooled = Make("{averaging: whole_set}");
  pooled->Add(Toy());
  pooled->Add(still);
  EXPECT_NEAR(ValuesOf(*pooled)["threeway_epe.epe_fd"], 0.1, 1e-6);
  auto empty = Make("{averaging: whole_set}");
  empty->Add(still);
  EXPECT_TRUE(std::isnan(ValuesOf(*empty)["threeway_epe.epe_fd"]));
  pooled->Reset();
  EXPECT_EQ(ValuesOf(*pooled)["threeway_epe.frames"], 0.0);
}

TEST(ThreewayEpe, BadFramesAndOptionsAreClearErrors) {
  teflow::MetricFrame f = Toy();
  f.prediction = torch::zeros({6, 3});
  EXPECT_THROW(Make("{}")->Add(f), teflow::ShapeError);
  EXPECT_THROW(Make("{averaging: pooled}"), teflow::ConfigError);
  EXPECT_THROW(Make("{dynamic_threshold: 0}"), teflow::ConfigError);
}

}  // namespace
