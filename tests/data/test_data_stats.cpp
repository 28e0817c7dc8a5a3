// `teflow stats`: every statistic of a hand-made two-frame scene against values computed by hand,
// the JSON round trip, --compare's refusal of mismatched crops, and the synthetic world's
// statistics for a fixed seed pinned with tolerances (docs/data.md has the measured values).
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "teflow/core/error.hpp"
#include "teflow/data/data_stats.hpp"
#include "teflow/data/synth.hpp"

namespace teflow {
namespace {

// Frame 0 (the ego does not move: identity poses, 0.1 s apart), six points:
//   0: ground at (5, 0)                       1: ground at (50, 0)  (outside the crop)
//   2: car (instance 3) at (3, 4), flow (0.5, 0, 0)      3: car (instance 3) at (6, 8), flow (0.3,
//   0, 0) 4: static pole at (0, 10), flow 0                     5: static wall at (40, 0), flow 0
//   (outside)
// Frame 1: the same points, no flow.
InMemoryScene HandMadeScene() {
  Frame f;
  f.scene = "hand";
  f.key = "0";
  f.timestamp_s = 0.0;
  f.points = torch::tensor({5.f,
                            0.f,
                            -1.6f,
                            50.f,
                            0.f,
                            -1.6f,
                            3.f,
                            4.f,
                            0.f,
                            6.f,
                            8.f,
                            0.f,
                            0.f,
                            10.f,
                            1.f,
                            40.f,
                            0.f,
                            1.f})
                 .view({6, 3});
  f.pose = torch::eye(4, torch::kFloat64);
  f.ground_mask = torch::tensor({1, 1, 0, 0, 0, 0}, torch::kBool);
  f.flow = torch::zeros({6, 3});
  f.flow[2][0] = 0.5f;
  f.flow[3][0] = 0.3f;
  f.flow_is_valid = torch::ones({6}, torch::kBool);
  f.flow_category = torch::tensor({0, 0, 19, 19, 0, 0}, torch::kUInt8);  // REGULAR_VEHICLE
  f.instance_id = torch::tensor({0, 0, 3, 3, 0, 0}, torch::kInt16);
  Frame g = f;
  g.key = "1";
  g.timestamp_s = 0.1;
  g.flow = torch::Tensor();
  g.flow_category = torch::Tensor();
  g.instance_id = torch::Tensor();
  g.flow_is_valid = torch::Tensor();
  return InMemoryScene("hand", {f, g});
}

TEST(DataStats, AHandMadeSceneGivesTheHandComputedValues) {
  const InMemoryScene scene = HandMadeScene();
  const DataStats s = ComputeDataStats({&scene}, DataStatsOptions(), "hand");
  EXPECT_EQ(s.frames, 2);
  EXPECT_DOUBLE_EQ(s.Value("points_per_frame"), 6.0);
  EXPECT_NEAR(s.Value("ground_share"), 100.0 * 4 / 12, 1e-9);
  // Non-ground in |x|, |y| <= 38.4: points 2, 3, 4 (the wall at x = 40 is outside).
  EXPECT_DOUBLE_EQ(s.Value("nonground_in_crop"), 3.0);
  // Frame 0 only has flow: 2 of its 3 cropped non-ground points move (> 0.05 m).
  EXPECT_NEAR(s.Value("dynamic_share"), 100.0 * 2 / 3, 1e-9);
  EXPECT_NEAR(s.Value("dynamic_share_median_frame"), 100.0 * 2 / 3, 1e-9);
  EXPECT_NEAR(s.Value("car_dynamic_share"), 100.0 * 2 / 3, 1e-9);
  EXPECT_DOUBLE_EQ(s.Value("other_vehicles_dynamic_share"), 0.0);
  // One moving car; its speed is the mean residual of its points over 0.1 s: (0.5 + 0.3) / 2 / 0.1.
  EXPECT_DOUBLE_EQ(s.Value("car_moving_per_frame"), 1.0);
  EXPECT_NEAR(s.Value("car_speed_p50"), 4.0, 1e-5);
  EXPECT_TRUE(std::isnan(s.Value("pedestrian_speed_p50")));
  // Horizontal ranges of every non-ground point, both frames: 5, 10, 10, 40 twice each:
  // sorted 5 5 10 10 10 10 40 40 -> median 10, p10 at position 0.7 -> 5, p90 at 6.3 -> 40.
  EXPECT_NEAR(s.Value("range_p50"), 10.0, 1e-6);
  EXPECT_NEAR(s.Value("range_p10"), 5.0, 1e-6);
  EXPECT_NEAR(s.Value("range_p90"), 40.0, 1e-6);
  // The car's two points, centroid range (5 + 10) / 2 = 7.5 m: one object of 2 points at 0-10 m.
  EXPECT_DOUBLE_EQ(s.Value("points_per_object_0_10m"), 2.0);
  EXPECT_TRUE(std::isnan(s.Value("points_per_object_10_20m")));
  // Labelled objects: 2 of frame 0's 3 cropped non-ground points.
  EXPECT_NEAR(s.Value("labelled_object_share"), 100.0 * 2 / 3, 1e-9);
  ASSERT_EQ(s.rows.size(), 2u);
  EXPECT_EQ(s.rows[0].dynamic_in_crop, 2);
  EXPECT_EQ(s.rows[0].moving_objects, 1);
  EXPECT_EQ(s.rows[1].dynamic_in_crop, -1);  // no flow
  EXPECT_THROW(s.Value("no_such_statistic"), ConfigError);
  // A tighter crop leaves out the pole at y = 10.
  DataStatsOptions tight;
  tight.crop = 9.0;
  EXPECT_DOUBLE_EQ(ComputeDataStats({&scene}, tight, "hand").Value("nonground_in_crop"), 2.0);
}

TEST(DataStats, JsonRoundTripsAndCompareRefusesMismatchedCrops) {
  const InMemoryScene scene = HandMadeScene();
  const DataStats a = ComputeDataStats({&scene}, DataStatsOptions(), "hand");
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("teflow_stats_" + std::to_string(getpid()) + ".json"))
                               .string();
  std::ofstream(file) << a.ToJson();
  const DataStats back = ReadDataStatsJson(file);
  EXPECT_DOUBLE_EQ(back.crop, 38.4);
  EXPECT_EQ(back.frames, 2);
  EXPECT_NEAR(back.Value("dynamic_share"), a.Value("dynamic_share"), 1e-9);
  EXPECT_TRUE(std::isnan(back.Value("pedestrian_speed_p50")));  // null in JSON
  const std::string table = CompareDataStats(a, back);
  EXPECT_NE(table.find("1.00"), std::string::npos);  // every ratio is 1
  DataStatsOptions other;
  other.crop = 50.0;
  const DataStats c = ComputeDataStats({&scene}, other, "hand at 50 m");
  try {
    CompareDataStats(c, back);
    FAIL() << "mismatched crops were compared";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("crops differ"), std::string::npos) << what;
    EXPECT_NE(what.find("50"), std::string::npos) << what;
    EXPECT_NE(what.find("38.4"), std::string::npos) << what;
  }
  std::ofstream(file) << "{\"experiment\": 1}";
  EXPECT_THROW(ReadDataStatsJson(file), ConfigError);
  std::filesystem::remove(file);
}

// The cpu world for seed 42069 (4 scenes, 20 frames, 4 of them read per scene): the values
// measured when the world was tuned to the real Argoverse 2 sweep (docs/data.md), with
// tolerances. A change to the generator that drifts them fails here.
TEST(DataStats, TheCpuWorldsStatisticsArePinned) {
  at::set_num_threads(2);
  const SynthPreset preset = SynthPresetNamed("cpu");
  std::vector<std::unique_ptr<Scene>> owned;
  std::vector<const Scene*> scenes;
  for (int i = 0; i < 4; ++i) {
    owned.push_back(std::make_unique<InMemoryScene>("s" + std::to_string(i),
                                                    GenerateSynthScene(preset, 42069, i, 20)));
    scenes.push_back(owned.back().get());
  }
  DataStatsOptions o;
  o.max_frames = 4;
  const DataStats s = ComputeDataStats(scenes, o, "synth:cpu");
  EXPECT_NEAR(s.Value("ground_share"), 20.72, 0.15 * 20.72);
  EXPECT_NEAR(s.Value("nonground_in_crop"), 15670.0, 0.1 * 15670.0);
  EXPECT_NEAR(s.Value("dynamic_share"), 3.99, 0.25 * 3.99);
  EXPECT_NEAR(s.Value("range_p50"), 18.19, 0.1 * 18.19);
  EXPECT_NEAR(s.Value("range_p90"), 37.07, 0.1 * 37.07);  // the distant returns' fall-off
  EXPECT_NEAR(s.Value("labelled_object_share"), 31.66, 0.2 * 31.66);  // 4 scenes: parked-heavy
  // Every kind of structure is there.
  for (const char* kind : {"building", "vegetation", "pole", "sign", "wall", "clutter"})
    EXPECT_GT(s.Value(std::string("structure_") + kind + "_share"), 0.0) << kind;
}

}  // namespace
}  // namespace teflow
