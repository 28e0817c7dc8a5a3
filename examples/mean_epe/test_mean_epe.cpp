// metric/mean_epe (the worked example of docs/writing-a-plugin.md): hand-computed values on the
// toy frame, the empty and reset cases, the option's error, and the metric conformance suite.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/api/metric.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/metric_testing.hpp"

namespace {

std::shared_ptr<teflow::Metric> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Metric>("mean_epe", yaml);
}

// Keys named after the plugin, a table, Reset, and the ShapeError
// (teflow/testing/metric_testing.hpp).
TEFLOW_METRIC_CONFORMANCE(MeanEpe, "mean_epe", "{}")

TEST(MeanEpe, ToyFrameByHand) {
  // Valid points p1–p6 (p7 is invalid): errors 0.02, 0.03, 0.1, 0.1, 0.01, 0.2 → mean 0.46 / 6.
  // Residuals ≥ 0.05: p3, p4, p6 (p5's 0.01 is static) → (0.1 + 0.1 + 0.2) / 3.
  auto metric = Make("{}");
  metric->Reset();
  metric->Add(teflow::testing::ToyMetricFrame());
  const auto values = teflow::testing::ValuesByKey(*metric);
  EXPECT_NEAR(values.at("mean_epe.all"), 0.46 / 6, 1e-6);
  EXPECT_NEAR(values.at("mean_epe.dynamic"), 0.4 / 3, 1e-6);
  EXPECT_NE(metric->Table().find("mean_epe.dynamic"), std::string::npos);
}

TEST(MeanEpe, ThresholdMovesPointsBetweenTheGroups) {
  auto metric = Make("{dynamic_threshold: 0.7}");  // only p6 (residual 1.0) is dynamic
  metric->Add(teflow::testing::ToyMetricFrame());
  EXPECT_NEAR(teflow::testing::ValuesByKey(*metric).at("mean_epe.dynamic"), 0.2, 1e-6);
}

TEST(MeanEpe, NothingAddedIsNaNAndResetForgets) {
  auto metric = Make("{}");
  EXPECT_TRUE(std::isnan(teflow::testing::ValuesByKey(*metric).at("mean_epe.all")));
  metric->Add(teflow::testing::ToyMetricFrame());
  metric->Reset();
  EXPECT_TRUE(std::isnan(teflow::testing::ValuesByKey(*metric).at("mean_epe.dynamic")));
}

TEST(MeanEpe, ClearErrors) { EXPECT_THROW(Make("{dynamic_threshold: 0}"), teflow::ConfigError); }

}  // namespace
