// teflow/testing/metric_testing.hpp — helpers for metric plugin tests (header-only).
//
// ToyMetricFrame() is the hand-worked toy example of reference/data-and-evaluation.md §3.9: one
// frame, pose flow (−1, 0, 0) everywhere, seven points whose residuals (gt − rigid, est − rigid)
// and classes the reference lists, with p6 beyond 35 m and p7 invalid. Its published results:
// three-way EPE_BS 0.025, EPE_FD 0.1, EPE_FS 0.01; bucketed BACKGROUND static 0.025, CAR dynamic
// 0.2.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

#include "teflow/api/metric.hpp"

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

}  // namespace teflow::testing
