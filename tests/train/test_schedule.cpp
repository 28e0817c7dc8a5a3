// Learning-rate schedules by hand: StepLR and OpenSceneFlow's WarmupCosLR, and the checks on
// their options.
#include <gtest/gtest.h>

#include <cmath>

#include "../framework/test_helpers.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {
namespace {

TEST(Schedule, StepHalvesEveryStepSizeEpochs) {
  TrainSection t;
  t.lr(2e-3).epochs(5);
  t.scheduler().name("step").step_size(2).gamma(0.5);
  EXPECT_DOUBLE_EQ(LearningRate(t, 0), 2e-3);
  EXPECT_DOUBLE_EQ(LearningRate(t, 1), 2e-3);
  EXPECT_DOUBLE_EQ(LearningRate(t, 2), 1e-3);
  EXPECT_DOUBLE_EQ(LearningRate(t, 4), 5e-4);
  t.scheduler().name("none");
  EXPECT_DOUBLE_EQ(LearningRate(t, 4), 2e-3);
}

TEST(Schedule, CosineWarmsUpLinearlyThenFallsToTheMinimum) {
  TrainSection t;
  t.lr(1e-3).epochs(5);
  t.scheduler().name("cosine").warmup_epochs(2).min_lr_factor(0.1);
  // e < W: lr (e + 1) / W; then 1e-4 + 0.45e-3 (1 + cos(pi (e - 2) / 3)).
  EXPECT_DOUBLE_EQ(LearningRate(t, 0), 0.5e-3);
  EXPECT_DOUBLE_EQ(LearningRate(t, 1), 1e-3);
  EXPECT_NEAR(LearningRate(t, 2), 1e-3, 1e-15);
  EXPECT_NEAR(LearningRate(t, 3), 1e-4 + 0.45e-3 * 1.5, 1e-15);
  EXPECT_NEAR(LearningRate(t, 4), 1e-4 + 0.45e-3 * 0.5, 1e-15);
  t.scheduler().warmup_epochs(0);  // no warm-up: the cosine starts at the peak
  EXPECT_NEAR(LearningRate(t, 0), 1e-3, 1e-15);
}

TEST(Schedule, OptionsAreChecked) {
  const auto check = [](const std::string& yaml) {
    ConfigNode n = ParseYaml(yaml, "train.yaml");
    n.SetPaths("train");
    return test::ErrorOf<ConfigError>([&] { OptionsFromConfig<TrainSection>(n); });
  };
  EXPECT_NE(check("{epochs: 2, scheduler: {name: cosine, warmup_epochs: 2}}")
                .find("warmup_epochs < epochs (2)"),
            std::string::npos);
  EXPECT_NE(
      check("{scheduler: {name: cosine, min_lr_factor: 1.5}}").find("0 <= min_lr_factor <= 1"),
      std::string::npos);
  EXPECT_NE(check("{scheduler: {name: cosin}}").find("cosine"), std::string::npos);
  EXPECT_NE(check("{checkpoint_every: -1}").find("checkpoint_every >= 0"), std::string::npos);
  EXPECT_NE(check("{validation: {every: -2}}").find("every >= 0"), std::string::npos);
  EXPECT_EQ(check("{epochs: 3, scheduler: {name: cosine, warmup_epochs: 2}}"), "<no exception>");
}

}  // namespace
}  // namespace teflow
