// StepProfile: the parts keep their first-use order, shares sum to one, the JSON and the log line
// carry the hand-computed values.
#include <gtest/gtest.h>

#include "teflow/train/step_profile.hpp"

namespace teflow {
namespace {

TEST(StepProfile, AccumulatesPartsInFirstUseOrderAndSharesOfTheTotal) {
  StepProfile p;
  EXPECT_EQ(p.Share("forward"), 0.0);  // nothing measured
  p.Add("window", 0.5);
  p.Add("forward", 1.0);
  p.CountStep();
  p.Add("window", 0.5);
  p.Add("forward", 2.0);
  p.CountStep();
  ASSERT_EQ(p.parts().size(), 2u);
  EXPECT_EQ(p.parts()[0].name, "window");
  EXPECT_DOUBLE_EQ(p.parts()[0].seconds, 1.0);
  EXPECT_DOUBLE_EQ(p.TotalSeconds(), 4.0);
  EXPECT_DOUBLE_EQ(p.Share("forward"), 0.75);
  EXPECT_DOUBLE_EQ(p.Share("window") + p.Share("forward"), 1.0);
  EXPECT_EQ(p.Share("backward"), 0.0);
  EXPECT_EQ(p.steps(), 2);
  EXPECT_EQ(p.Json(),
            "{\"steps\": 2, \"seconds\": 4, \"parts\": [{\"name\": \"window\", \"seconds\": 1, "
            "\"ms_per_step\": 500, "
            "\"share\": 0.25}, {\"name\": \"forward\", \"seconds\": 3, \"ms_per_step\": 1500, "
            "\"share\": 0.75}]}\n");
  EXPECT_EQ(p.Summary(), "2 steps, 2.000 s/step: window 25.0 %, forward 75.0 %");
}

TEST(StepProfile, TimerLapsAddTheElapsedTimeToEachPart) {
  StepProfile p;
  StepTimer timer(p);
  timer.Lap("a");
  timer.Lap("b");
  ASSERT_EQ(p.parts().size(), 2u);
  EXPECT_GE(p.parts()[0].seconds, 0.0);
  EXPECT_GE(p.parts()[1].seconds, 0.0);
  EXPECT_LT(p.TotalSeconds(), 1.0);  // two laps with nothing between them
}

}  // namespace
}  // namespace teflow
