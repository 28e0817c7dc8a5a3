// metric/bucketed_epe: the reference's hand-worked toy example, perfect and ego-motion-only
// predictions, empty cells, and the range options.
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
  return teflow::testing::MakeTestPlugin<teflow::Metric>("bucketed_epe", yaml);
}

// Keys named after the plugin, a table, Reset, and the ShapeError
// (teflow/testing/metric_testing.hpp).
TEFLOW_METRIC_CONFORMANCE(BucketedEpe, "bucketed_epe", "{}")

TEST(BucketedEpe, ToyExampleGivesTheReferenceTable) {
  auto m = Make("{}");
  m->Add(ToyMetricFrame());
  auto v = ValuesByKey(*m);
  EXPECT_NEAR(v["bucketed_epe.static.background"], 0.025, 1e-6);
  EXPECT_TRUE(std::isnan(v["bucketed_epe.dynamic.background"]));
  EXPECT_TRUE(std::isnan(v["bucketed_epe.static.car"]));
  EXPECT_NEAR(v["bucketed_epe.dynamic.car"], 0.2, 1e-6);  // 0.1 / 0.5 in bucket [0.48, 0.52)
  EXPECT_NEAR(v["bucketed_epe.static.pedestrian"], 0.01, 1e-6);
  EXPECT_TRUE(std::isnan(v["bucketed_epe.dynamic.pedestrian"]));
  EXPECT_TRUE(std::isnan(v["bucketed_epe.static.other_vehicles"]));
  EXPECT_TRUE(std::isnan(v["bucketed_epe.dynamic.wheeled_vru"]));
  EXPECT_NEAR(v["bucketed_epe.static.mean"], 0.0175, 1e-6);
  EXPECT_NEAR(v["bucketed_epe.dynamic.mean"], 0.2, 1e-6);
  EXPECT_NE(m->Table().find("CAR"), std::string::npos);
}

TEST(BucketedEpe, PerfectIsZeroAndEgoMotionOnlyIsOnePerMovingClass) {
  teflow::MetricFrame f = ToyMetricFrame();
  f.category = torch::tensor({0, 0, 19, 7, 4, 19, 19}, torch::kUInt8);  // car, bus, cyclist moving
  f.gt_flow = f.pose_flow + torch::tensor({{0.f, 0.f, 0.f},
                                           {0.f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f},
                                           {0.f, 1.3f, 0.f},
                                           {0.2f, 0.1f, 0.f},
                                           {1.0f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f}});
  f.prediction = f.gt_flow.clone();
  auto perfect = Make("{}");
  perfect->Add(f);
  for (const auto& [k, v] : ValuesByKey(*perfect)) {
    if (k != "bucketed_epe.frames" && !std::isnan(v)) {
      EXPECT_NEAR(v, 0.0, 1e-7) << k;
    }
  }
  // The field's "Ego Motion Flow" row: predicting the pose flow gives 1.000 for every moving class.
  f.prediction = f.pose_flow.clone();
  auto ego = Make("{}");
  ego->Add(f);
  auto v = ValuesByKey(*ego);
  EXPECT_NEAR(v["bucketed_epe.dynamic.car"], 1.0, 1e-9);
  EXPECT_NEAR(v["bucketed_epe.dynamic.other_vehicles"], 1.0, 1e-9);
  EXPECT_NEAR(v["bucketed_epe.dynamic.wheeled_vru"], 1.0, 1e-9);
  EXPECT_TRUE(
      std::isnan(v["bucketed_epe.dynamic.pedestrian"]));  // no pedestrian: NaN, skipped in the mean
  EXPECT_NEAR(v["bucketed_epe.dynamic.mean"], 1.0, 1e-9);
}

TEST(BucketedEpe, RangeOptionsAndPointWeightedAccumulation) {
  // Without a range cut p6 (40 m, car, 1.0 m/frame, error 0.2) adds a bucket [1.0, 1.04): 0.2
  // / 1.0.
  auto all = Make("{range_shape: none}");
  all->Add(ToyMetricFrame());
  EXPECT_NEAR(ValuesByKey(*all)["bucketed_epe.dynamic.car"], (0.2 + 0.2) / 2.0, 1e-6);
  // Official box |x|, |y| < 35 keeps the same points as the radius for this frame.
  auto box = Make("{range_shape: box}");
  box->Add(ToyMetricFrame());
  EXPECT_NEAR(ValuesByKey(*box)["bucketed_epe.dynamic.car"], 0.2, 1e-6);
  // Two frames are pooled point by point: the same frame twice leaves every value unchanged.
  auto twice = Make("{}");
  twice->Add(ToyMetricFrame());
  twice->Add(ToyMetricFrame());
  EXPECT_NEAR(ValuesByKey(*twice)["bucketed_epe.static.background"], 0.025, 1e-6);
  EXPECT_EQ(ValuesByKey(*twice)["bucketed_epe.frames"], 2.0);
  EXPECT_THROW(Make("{range_shape: square}"), teflow::ConfigError);
}

TEST(BucketedEpe, PerBucketTableListsEveryNonEmptyDynamicCell) {
  // The toy frame's two kept moving car points: speed 0.5, error 0.1 each, in bucket [0.48, 0.52).
  auto detailed = Make("{per_bucket: true}");
  detailed->Add(ToyMetricFrame());
  const std::string table = detailed->Table();
  EXPECT_NE(table.find("CAR              [0.48, 0.52)         2    0.500    0.100    0.200"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("CAR              below 0.4: 0 buckets, mean ratio nan; from 0.4: 1 "
                       "buckets, mean ratio 0.2000"),
            std::string::npos)
      << table;
  // A second car point at 0.1 m/frame, 0.05 off: a slow bucket of its own, weighing as much as the
  // fast one.
  teflow::MetricFrame f = ToyMetricFrame();
  f.category = torch::tensor({0, 0, 19, 19, 16, 19, 19}, torch::kUInt8);
  f.gt_flow = f.pose_flow + torch::tensor({{0.f, 0.f, 0.f},
                                           {0.f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f},
                                           {0.1f, 0.f, 0.f},
                                           {0.f, 0.f, 0.f},
                                           {1.0f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f}});
  f.prediction = f.gt_flow + torch::tensor({{0.f, 0.f, 0.f},
                                            {0.f, 0.f, 0.f},
                                            {0.1f, 0.f, 0.f},
                                            {0.f, 0.05f, 0.f},
                                            {0.f, 0.f, 0.f},
                                            {0.f, 0.f, 0.f},
                                            {0.f, 0.f, 0.f}});
  auto two = Make("{per_bucket: true}");
  two->Add(f);
  EXPECT_NE(two->Table().find("[0.08, 0.12)         1    0.100    0.050    0.500"),
            std::string::npos)
      << two->Table();
  EXPECT_NEAR(ValuesByKey(*two)["bucketed_epe.dynamic.car"], (0.2 + 0.5) / 2.0, 1e-6);
  // Off by default: the table is the class summary only.
  auto plain = Make("{}");
  plain->Add(ToyMetricFrame());
  EXPECT_EQ(plain->Table().find("per bucket"), std::string::npos);
}

}  // namespace
