// teflow/testing/metric_testing.hpp — helpers for metric plugin tests (header-only).
//
// ToyMetricFrame() is the hand-worked toy example of reference/data-and-evaluation.md §3.9: one
// frame, pose flow (−1, 0, 0) everywhere, seven points whose residuals (gt − rigid, est − rigid)
// and classes the reference lists, with p6 beyond 35 m and p7 invalid. Its published results:
// three-way EPE_BS 0.025, EPE_FD 0.1, EPE_FS 0.01; bucketed BACKGROUND static 0.025, CAR dynamic
// 0.2.
//
// The checks every metric passes, in one line of its test file:
//   TEFLOW_METRIC_CONFORMANCE(ThreewayEpe, "threeway_epe", "{}")
// every value's key starts with the plugin's name and a dot (validation picks a monitor's metric by
// that first part), Table() says something once a frame is added, Reset() forgets every frame, and
// a prediction of the wrong shape is a ShapeError.
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "teflow/api/metric.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/plugin_fixture.hpp"

namespace teflow::testing {

inline MetricFrame ToyMetricFrame() {
  MetricFrame f;
  f.scene = "toy";
  f.key = "0";
  f.points = torch::tensor({{10.f, 0.f, 0.f},
                            {20.f, 5.f, 0.f},
                            {15.f, 3.f, 0.f},
                            {16.f, 3.f, 0.f},
                            {8.f, -2.f, 0.f},
                            {40.f, 0.f, 0.f},
                            {12.f, 1.f, 0.f}});
  f.pose_flow = torch::tensor({-1.f, 0.f, 0.f}).repeat({7, 1});
  f.gt_flow = f.pose_flow + torch::tensor({{0.f, 0.f, 0.f},
                                           {0.f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f},
                                           {0.01f, 0.f, 0.f},
                                           {1.0f, 0.f, 0.f},
                                           {0.5f, 0.f, 0.f}});
  f.prediction = f.pose_flow + torch::tensor({{0.02f, 0.f, 0.f},
                                              {0.f, 0.03f, 0.f},
                                              {0.4f, 0.f, 0.f},
                                              {0.5f, 0.1f, 0.f},
                                              {0.f, 0.f, 0.f},
                                              {0.8f, 0.f, 0.f},
                                              {0.f, 0.f, 0.f}});
  f.category = torch::tensor({0, 0, 19, 19, 17, 19, 19}, torch::kUInt8);
  f.valid = torch::tensor({true, true, true, true, true, true, false});
  return f;
}

/// A metric's values by key.
inline std::map<std::string, double> ValuesByKey(const Metric& metric) {
  std::map<std::string, double> out;
  for (const MetricValue& v : metric.Values()) out[v.key] = v.value;
  return out;
}

/// Two value maps equal, NaN equal to NaN.
inline void ExpectSameValues(const std::map<std::string, double>& a,
                             const std::map<std::string, double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [key, value] : a) {
    ASSERT_TRUE(b.count(key)) << key;
    if (std::isnan(value)) {
      EXPECT_TRUE(std::isnan(b.at(key))) << key;
    } else {
      EXPECT_DOUBLE_EQ(value, b.at(key)) << key;
    }
  }
}

inline void ExpectMetricConformance(const std::function<std::shared_ptr<Metric>()>& make,
                                    const std::string& name) {
  const auto fresh = make();
  fresh->Reset();
  fresh->Add(ToyMetricFrame());
  const std::map<std::string, double> once = ValuesByKey(*fresh);
  ASSERT_FALSE(once.empty());
  for (const auto& [key, value] : once) EXPECT_EQ(key.rfind(name + ".", 0), 0u) << key;
  EXPECT_FALSE(fresh->Table().empty());
  // Reset forgets: two frames, a reset, then the toy frame alone gives the same values.
  MetricFrame other = ToyMetricFrame();
  other.prediction = other.pose_flow;
  fresh->Add(other);
  fresh->Reset();
  fresh->Add(ToyMetricFrame());
  ExpectSameValues(once, ValuesByKey(*fresh));
  MetricFrame bad = ToyMetricFrame();
  bad.prediction = bad.prediction.narrow(0, 0, 3);  // 3 predictions for 7 points
  EXPECT_THROW(make()->Add(bad), ShapeError);
}

}  // namespace teflow::testing

/// The metric conformance suite of the plugin under test (`name`, YAML options `yaml`) as one test
/// of `Suite`.
#define TEFLOW_METRIC_CONFORMANCE(Suite, name, yaml)                                           \
  TEST(Suite, ConformanceKeysTableResetAndShapes) {                                            \
    ::teflow::testing::ExpectMetricConformance(                                                \
        [] { return ::teflow::testing::MakeTestPlugin<::teflow::Metric>(name, yaml); }, name); \
  }
