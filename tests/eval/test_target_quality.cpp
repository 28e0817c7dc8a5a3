// Target and label quality against a hand-computed case: two windows of one object, a label false
// positive, a cluster without a target, missed dynamic points and an invalid ground truth.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/eval/target_quality.hpp"

namespace teflow {
namespace {

ClusterSupervision Record(int64_t cluster, std::array<double, 3> target, bool has_target = true) {
  ClusterSupervision r;
  r.cluster = cluster;
  r.winner = has_target ? 0 : -1;
  r.target = target;
  return r;
}

// Points 0–3: object 5, truth (1, 0, 0), labelled dynamic, cluster 1. Points 4–5: truth zero
// (objects 6 and 0), labelled dynamic, cluster 2 (not moving: a label false positive). Points 6–7:
// object 7 moving (0.5, 0, 0) but labelled static. Points 8–9: static and labelled static; point
// 9's ground truth is invalid. Object 5 is a car (AV2 REGULAR_VEHICLE, 19), the rest background.
Window First() {
  Window w;
  w.scene = "s";
  w.frame_index = 4;
  w.points = torch::zeros({10, 3});
  w.gt_flow = torch::zeros({10, 3});
  w.gt_flow.slice(0, 0, 4).select(1, 0).fill_(1.0);
  w.gt_flow.slice(0, 6, 8).select(1, 0).fill_(0.5);
  w.gt_flow[9][0] = 7.0;  // invalid: never counted
  w.gt_valid = torch::ones({10}, torch::kBool);
  w.gt_valid[9] = false;
  w.gt_instance = torch::tensor({5, 5, 5, 5, 6, 0, 7, 7, 0, 0}, torch::kInt64);
  w.gt_category = torch::tensor({19, 19, 19, 0, 0, 0, 16, 16, 0, 0}, torch::kInt64);
  w.dynamic = torch::tensor({1, 1, 1, 1, 1, 1, 0, 0, 0, 0}, torch::kBool);
  w.cluster = torch::tensor({1, 1, 1, 1, 2, 2, 0, 0, 0, 0}, torch::kInt64);
  return w;
}

// The next frame: object 5 alone, truth (1.1, 0, 0), labelled and clustered.
Window Second() {
  Window w;
  w.scene = "s";
  w.frame_index = 5;
  w.points = torch::zeros({4, 3});
  w.gt_flow = torch::zeros({4, 3});
  w.gt_flow.select(1, 0).fill_(1.1);
  w.gt_valid = torch::ones({4}, torch::kBool);
  w.gt_instance = torch::full({4}, 5, torch::kInt64);
  w.gt_category = torch::full({4}, 19, torch::kInt64);
  w.dynamic = torch::ones({4}, torch::kBool);
  w.cluster = torch::ones({4}, torch::kInt64);
  return w;
}

TEST(TargetQuality, EqualsTheHandComputedCase) {
  TargetQualityAccumulator acc;
  acc.Add(First(), {Record(1, {0.8, 0.6, 0.0}), Record(2, {0.3, 0.0, 0.0}), Record(3, {}, false)});
  acc.Add(Second(), {Record(1, {1.0, 0.0, 0.0})});
  const TargetQuality q = acc.Result();
  EXPECT_EQ(q.windows, 2);
  EXPECT_EQ(q.windows_with_truth, 2);
  EXPECT_EQ(q.clusters, 4);
  EXPECT_EQ(q.without_target, 1);
  EXPECT_EQ(q.moving, 2);
  EXPECT_EQ(q.not_moving, 1);
  // Errors: ‖(0.8, 0.6) − (1, 0)‖ = √0.4 and ‖(1, 0) − (1.1, 0)‖ = 0.1; median of two = their mean.
  const double e1 = std::sqrt(0.4), e2 = 0.1;
  EXPECT_NEAR(q.epe_median, 0.5 * (e1 + e2), 1e-6);
  EXPECT_NEAR(q.epe_mean, 0.5 * (e1 + e2), 1e-6);
  EXPECT_NEAR(q.angle_median_deg, 0.5 * (std::acos(0.8) * 180.0 / M_PI + 0.0), 1e-4);
  EXPECT_NEAR(q.magnitude_error_median, 0.5 * (0.0 + 0.1 / 1.1), 1e-6);
  EXPECT_NEAR(q.share_over_1m, 0.0, 1e-12);
  EXPECT_NEAR(q.not_moving_target_median, 0.3, 1e-12);
  // Object 5 in frames 4 and 5: target change ‖(1, 0) − (0.8, 0.6)‖ = √0.4, truth change 0.1.
  EXPECT_EQ(q.f2f_pairs, 1);
  EXPECT_NEAR(q.f2f_change, e1, 1e-6);
  EXPECT_NEAR(q.truth_f2f_change, 0.1, 1e-6);
  // Labels over valid points: static in truth {4, 5, 8}, labelled static {8}: SA 1/3; dynamic in
  // truth {0–3, 6, 7} + 4 of the second window, labelled dynamic 4 + 4: DA 8/10.
  EXPECT_NEAR(q.static_accuracy, 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(q.dynamic_accuracy, 0.8, 1e-9);
  EXPECT_EQ(q.label_points, 13);
  // Purity: cluster 1 all object 5 (4 of 4), cluster 2 objects 6 and 0 (1 of 2), second window 4
  // of 4.
  EXPECT_NEAR(q.cluster_purity, 9.0 / 10.0, 1e-9);
  ASSERT_EQ(q.samples.size(), 3u);
  EXPECT_EQ(q.samples[0].object, 5);
  EXPECT_EQ(q.samples[0].points, 4);
  EXPECT_TRUE(q.note.empty());
  EXPECT_NEAR(q.Values().at("labels.dynamic_accuracy"), 0.8, 1e-9);
  EXPECT_NE(q.ToJson().find("\"targets.epe_median\""), std::string::npos);
  // By class: object 5's clusters are cars (three of four points in the first window, all in the
  // second), the only moving clusters; the label false positive (cluster 2) is background, not
  // moving, and counts nowhere.
  EXPECT_EQ(q.samples[0].meta_class, static_cast<int>(MetaClass::kCar));
  EXPECT_EQ(q.samples[1].meta_class, static_cast<int>(MetaClass::kBackground));
  EXPECT_EQ(q.moving_by_class[static_cast<std::size_t>(MetaClass::kCar)], 2);
  EXPECT_NEAR(
      q.epe_median_by_class[static_cast<std::size_t>(MetaClass::kCar)], 0.5 * (e1 + e2), 1e-6);
  EXPECT_NEAR(q.Values().at("targets.car.epe_mean"), 0.5 * (e1 + e2), 1e-6);
  EXPECT_EQ(q.moving_by_class[static_cast<std::size_t>(MetaClass::kPedestrian)], 0);
  EXPECT_TRUE(std::isnan(q.Values().at("targets.pedestrian.epe_median")));
  EXPECT_EQ(TargetQualityByClass(q), "car 2: 0.366 / 0.366");
  EXPECT_NE(q.ToJson().find("\"class\": \"car\""), std::string::npos);
}

TEST(TargetQuality, WindowsWithoutGroundTruthGiveANoteNotNumbers) {
  TargetQualityAccumulator acc;
  Window w = First();
  StripGroundTruth(w);
  acc.Add(w, {Record(1, {1.0, 0.0, 0.0})});
  const TargetQuality q = acc.Result();
  EXPECT_EQ(q.windows, 1);
  EXPECT_EQ(q.windows_with_truth, 0);
  EXPECT_TRUE(std::isnan(q.epe_median));
  EXPECT_TRUE(std::isnan(q.dynamic_accuracy));
  EXPECT_NE(q.note.find("no ground truth"), std::string::npos) << q.note;
}

}  // namespace
}  // namespace teflow
