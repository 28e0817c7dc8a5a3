// Training-time augmentation (OpenSceneFlow's train_aug) on a hand-made window: the height shift
// and the flips by hand, the jitter's bounds and spread, that flows stay consistent with the
// points, that the input window's tensors are never modified, determinism, and the option checks.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <random>

#include "../framework/test_helpers.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/train/augment.hpp"

namespace teflow {
namespace {

Window TwoPointWindow() {
  Window w;
  w.points = torch::tensor({{1.0F, 2.0F, 0.5F}, {-3.0F, 4.0F, 1.0F}});
  w.pose_flow = torch::tensor({{0.5F, 0.0F, 0.0F}, {0.5F, 0.1F, 0.0F}});
  w.original = w.points - w.pose_flow;
  w.gt_flow = torch::tensor({{1.0F, -0.5F, 0.1F}, {0.0F, 0.0F, 0.0F}});
  w.stored_flow = torch::tensor({{0.2F, 0.3F, -0.1F}, {0.0F, 1.0F, 0.0F}});  // a teacher's residual
  WindowFrame next;
  next.offset = 1;
  next.points = torch::tensor({{2.0F, 1.5F, 0.6F}});
  next.gt_flow = torch::tensor({{0.9F, -0.4F, 0.0F}});
  w.frames.push_back(next);
  return w;
}

TEST(Augment, HeightAndBothFlipsByHand) {
  AugmentSection a;
  a.enabled(true).height_p(1.0).height_range({1.5, 1.5}).flip_p(1.0).jitter_sigma(0.0);
  const Window in = TwoPointWindow();
  Window w = in;
  Mt19937_64 rng(1);
  const AugmentDraw d = AugmentWindow(w, a, rng);
  EXPECT_DOUBLE_EQ(d.height, 1.5);
  EXPECT_TRUE(d.flip_x && d.flip_y);
  EXPECT_TRUE(
      torch::allclose(w.points, torch::tensor({{-1.0F, -2.0F, 2.0F}, {3.0F, -4.0F, 2.5F}})));
  EXPECT_TRUE(torch::allclose(w.gt_flow, torch::tensor({{-1.0F, 0.5F, 0.1F}, {0.0F, 0.0F, 0.0F}})));
  EXPECT_TRUE(torch::allclose(
      w.stored_flow,
      torch::tensor({{-0.2F, -0.3F, -0.1F}, {0.0F, -1.0F, 0.0F}})));  // mirrored with the points
  EXPECT_TRUE(
      torch::allclose(w.pose_flow, torch::tensor({{-0.5F, 0.0F, 0.0F}, {-0.5F, -0.1F, 0.0F}})));
  EXPECT_TRUE(torch::allclose(w.points - w.original,
                              w.pose_flow));  // the ego-motion still maps original to points
  EXPECT_TRUE(torch::allclose(w.frames[0].points, torch::tensor({{-2.0F, -1.5F, 2.1F}})));
  EXPECT_TRUE(torch::allclose(w.frames[0].gt_flow, torch::tensor({{-0.9F, 0.4F, 0.0F}})));
  // The input's tensors are untouched (a cached window can be augmented again).
  EXPECT_TRUE(torch::equal(in.points, TwoPointWindow().points));
  EXPECT_TRUE(torch::equal(in.frames[0].points, TwoPointWindow().frames[0].points));
  EXPECT_TRUE(torch::equal(in.gt_flow, TwoPointWindow().gt_flow));
}

TEST(Augment, NothingDrawnLeavesTheWindowAsItWas) {
  AugmentSection a;
  a.enabled(true).height_p(0.0).flip_p(0.0).jitter_sigma(0.0);
  Window w = TwoPointWindow();
  Mt19937_64 rng(2);
  const AugmentDraw d = AugmentWindow(w, a, rng);
  EXPECT_EQ(d.height, 0.0);
  EXPECT_FALSE(d.flip_x || d.flip_y);
  EXPECT_TRUE(torch::equal(w.points, TwoPointWindow().points));
  EXPECT_TRUE(torch::equal(w.gt_flow, TwoPointWindow().gt_flow));
}

TEST(Augment, JitterIsClippedHasTheSpreadAndMovesOriginalWithPoints) {
  AugmentSection a;
  a.enabled(true).height_p(0.0).flip_p(0.0).jitter_sigma(0.01).jitter_clip(0.015);
  Window w;
  w.points = torch::zeros({20000, 3});
  w.pose_flow = torch::full({20000, 3}, 0.25F);
  w.original = w.points - w.pose_flow;
  w.gt_flow = torch::ones({20000, 3});
  Mt19937_64 rng(3);
  AugmentWindow(w, a, rng);
  EXPECT_LE(w.points.abs().max().item<float>(), 0.015F + 1e-7F);
  EXPECT_GT(w.points.abs().max().item<float>(), 0.0145F);  // the clip is reached (1.5 sd)
  // Clipped (winsorized) at c = 1.5 sd: Var = sd²[(2Φ(c) − 1) − 2cφ(c) + 2c²(1 − Φ(c))] = 0.7785
  // sd² (computed by hand), so the sd is 0.882 · 0.01 = 0.0088.
  const double sd = w.points.std().item<double>();
  EXPECT_GT(sd, 0.0084);
  EXPECT_LT(sd, 0.0092);
  EXPECT_NEAR(w.points.mean().item<double>(), 0.0, 3e-4);
  EXPECT_TRUE(torch::allclose(w.points - w.original, w.pose_flow, 1e-6, 1e-6));
  EXPECT_TRUE(torch::equal(w.gt_flow, torch::ones({20000, 3})));  // flows are not jittered
}

TEST(Augment, TheSameGeneratorDrawsTheSameAugmentation) {
  AugmentSection a;
  a.enabled(true).flip_p(0.5);
  int flips = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    Window w1 = TwoPointWindow(), w2 = TwoPointWindow();
    Mt19937_64 r1(seed), r2(seed);
    const AugmentDraw d1 = AugmentWindow(w1, a, r1), d2 = AugmentWindow(w2, a, r2);
    EXPECT_EQ(d1.height, d2.height);
    EXPECT_EQ(d1.flip_x, d2.flip_x);
    EXPECT_TRUE(torch::equal(w1.points, w2.points));
    flips += d1.flip_x ? 1 : 0;
  }
  EXPECT_GT(flips, 5);  // p = 0.5 over 40 draws: both outcomes occur
  EXPECT_LT(flips, 35);
}

TEST(Augment, OptionsAreChecked) {
  const auto check = [](const std::string& yaml) {
    ConfigNode n = ParseYaml(yaml, "train.yaml");
    n.SetPaths("train");
    return test::ErrorOf<ConfigError>([&] { OptionsFromConfig<TrainSection>(n); });
  };
  EXPECT_NE(check("{augment: {height_range: [2.0, -0.5]}}").find("low <= high"), std::string::npos);
  EXPECT_NE(check("{augment: {height_range: [1.0]}}").find("two values"), std::string::npos);
  EXPECT_NE(check("{augment: {flip_p: 1.5}}").find("0 <= flip_p <= 1"), std::string::npos);
  EXPECT_NE(check("{augment: {jitter_sigma: -0.1}}").find("jitter_sigma >= 0"), std::string::npos);
  EXPECT_EQ(check("{augment: {enabled: true}}"), "<no exception>");
}

}  // namespace
}  // namespace teflow
