// metric/range_epe on the hand-worked toy example of reference/data-and-evaluation.md §3.9.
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
  return teflow::testing::MakeTestPlugin<teflow::Metric>("range_epe", yaml);
}

// Keys named after the plugin, a table, Reset, and the ShapeError
// (teflow/testing/metric_testing.hpp).
TEFLOW_METRIC_CONFORMANCE(RangeEpe, "range_epe", "{}")

TEST(RangeEpe, ToyExampleGivesTheReferenceNumbers) {
  // Static 0-35: p1, p2, p5 (0.02, 0.03, 0.01) -> 0.02; dynamic 0-35: p3, p4 -> 0.1; dynamic
  // 35-50: p6 at 40 m (no radius cut here) -> 0.2; p7 is invalid. Means 0.02 and 0.15.
  auto m = Make("{}");
  m->Add(ToyMetricFrame());
  auto v = ValuesByKey(*m);
  EXPECT_NEAR(v["range_epe.static.0_35"], 0.02, 1e-6);
  EXPECT_NEAR(v["range_epe.dynamic.0_35"], 0.1, 1e-6);
  EXPECT_NEAR(v["range_epe.dynamic.35_50"], 0.2, 1e-6);
  EXPECT_TRUE(std::isnan(v["range_epe.static.35_50"]));
  EXPECT_TRUE(std::isnan(v["range_epe.dynamic.100_inf"]));
  EXPECT_NEAR(v["range_epe.static.mean"], 0.02, 1e-6);
  EXPECT_NEAR(v["range_epe.dynamic.mean"], 0.15, 1e-6);
  EXPECT_EQ(v["range_epe.points.0_35"], 5.0);
  EXPECT_EQ(v["range_epe.points.35_50"], 1.0);
  EXPECT_NE(m->Table().find("35-50 m"), std::string::npos) << m->Table();
}

TEST(RangeEpe, CountWeightedOverFramesThresholdAndOptions) {
  // A second frame with one static point of error 0.5 at 10 m: the static 0-35 cell becomes
  // (0.02 * 3 + 0.5) / 4 = 0.14 — count-weighted, not a mean of per-frame means.
  teflow::MetricFrame f;
  f.points = torch::tensor({{10.f, 0.f, 0.f}});
  f.pose_flow = torch::zeros({1, 3});
  f.gt_flow = torch::tensor({{0.13f, 0.f, 0.f}});  // 1.3 m/s at 10 Hz: static (< 1.4)
  f.prediction = f.gt_flow + torch::tensor({{0.f, 0.5f, 0.f}});
  f.valid = torch::ones({1}, torch::kBool);
  f.category = torch::zeros({1}, torch::kUInt8);
  auto m = Make("{}");
  m->Add(ToyMetricFrame());
  m->Add(f);
  EXPECT_NEAR(ValuesByKey(*m)["range_epe.static.0_35"], 0.14, 1e-6);
  // At 20 Hz the same point moves 2.6 m/s: dynamic.
  auto fast = Make("{frame_rate: 20}");
  fast->Add(f);
  EXPECT_NEAR(ValuesByKey(*fast)["range_epe.dynamic.0_35"], 0.5, 1e-6);
  auto custom = Make("{edges: [0, 5]}");
  custom->Add(f);
  EXPECT_NEAR(ValuesByKey(*custom)["range_epe.static.5_inf"], 0.5, 1e-6);
  EXPECT_THROW(Make("{edges: [0, 50, 35]}"), teflow::ConfigError);
  EXPECT_THROW(Make("{edges: [10, 50]}"), teflow::ConfigError);
  // A perfect prediction is 0 in every non-empty cell.
  teflow::MetricFrame perfect = ToyMetricFrame();
  perfect.prediction = perfect.gt_flow.clone();
  auto zero = Make("{}");
  zero->Add(perfect);
  for (const auto& [key, value] : ValuesByKey(*zero)) {
    if (key.find(".points.") == std::string::npos && key != "range_epe.frames" &&
        !std::isnan(value)) {
      EXPECT_EQ(value, 0.0) << key;
    }
  }
}

}  // namespace
