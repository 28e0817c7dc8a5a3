// The synthetic world: exact ground truth (background flow = pose flow; every agent moves
// rigidly and its points land on the same agent in frame t+1), determinism, presets, layout.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {
namespace {

torch::Tensor ToWorld(const torch::Tensor& points, const torch::Tensor& pose) {
  return TransformPoints(points.to(torch::kFloat64).to(torch::kFloat32), pose);
}

// Residual of the best rigid fit (Kabsch) of a -> b, both [M, 3] float64.
double RigidFitResidual(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor ca = a.mean(0), cb = b.mean(0);
  const torch::Tensor h = (a - ca).t().matmul(b - cb);
  auto [u, s, vh] = torch::linalg_svd(h);
  torch::Tensor r = vh.t().matmul(u.t());
  if (torch::det(r).item<double>() < 0) {
    vh[2] = -vh[2];
    r = vh.t().matmul(u.t());
  }
  const torch::Tensor fitted = (a - ca).matmul(r.t()) + cb;
  return (fitted - b).norm(2, 1).max().item<double>();
}

class SynthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    at::set_num_threads(2);
    SynthPreset p = SynthPresetNamed("smoke");
    p.cars = 8;
    p.pedestrians = 8;
    p.cyclists = 3;
    frames_ = new std::vector<Frame>(GenerateSynthScene(p, 7, 0, 10));
  }
  static void TearDownTestSuite() { delete frames_; }
  static std::vector<Frame>* frames_;
};
std::vector<Frame>* SynthTest::frames_ = nullptr;

TEST_F(SynthTest, FramesFollowTheOpenSceneFlowLayout) {
  const auto& frames = *frames_;
  ASSERT_EQ(frames.size(), 10u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame& f = frames[k];
    ASSERT_GT(f.size(), 1000);
    EXPECT_EQ(f.points.scalar_type(), torch::kFloat32);
    EXPECT_NO_THROW(CheckRigid(f.pose, "pose"));
    EXPECT_EQ(f.ground_mask.size(0), f.size());
    EXPECT_EQ(f.flow.defined(), k + 1 < frames.size());  // the last frame has no ground truth
  }
  EXPECT_LT(std::stoll(frames[0].key), std::stoll(frames[1].key));
  EXPECT_EQ(std::stoll(frames[1].key) - std::stoll(frames[0].key), 100000000LL);  // 10 Hz in ns
}

TEST_F(SynthTest, BackgroundFlowEqualsPoseFlow) {
  const auto& frames = *frames_;
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    const Frame& f = frames[k];
    const torch::Tensor pose_flow =
        TransformPoints(f.points, RelativePose(f.pose, frames[k + 1].pose)) - f.points;
    const torch::Tensor background = f.instance_id == 0;
    ASSERT_GT(background.sum().item<int64_t>(), 0);
    const double err = (f.flow - pose_flow).index({background}).abs().max().item<double>();
    EXPECT_LT(err, 2e-4) << "frame " << k;
  }
}

TEST_F(SynthTest, EveryAgentMovesRigidlyAndLandsOnItselfInTheNextFrame) {
  const auto& frames = *frames_;
  int checked = 0, moving = 0;
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    const Frame& f = frames[k];
    const Frame& next = frames[k + 1];
    const torch::Tensor now = ToWorld(f.points, f.pose).to(torch::kFloat64);
    const torch::Tensor then = ToWorld(f.points + f.flow, next.pose).to(torch::kFloat64);
    const torch::Tensor next_world = ToWorld(next.points, next.pose).to(torch::kFloat64);
    // The last frame has no labels; its agents are identified through the previous frame only.
    const torch::Tensor next_instance =
        next.instance_id.defined() ? next.instance_id : torch::Tensor();
    std::set<int> ids;
    for (int64_t i = 0; i < f.size(); ++i) ids.insert(f.instance_id[i].item<int>());
    for (int id : ids) {
      if (id == 0) continue;
      const torch::Tensor mask = f.instance_id == id;
      const torch::Tensor a = now.index({mask}), b = then.index({mask});
      if (a.size(0) < 4) continue;
      // Rigid: one transform explains every point of the agent (float32 coordinates far from
      // the origin: allow a millimetre).
      EXPECT_LT(RigidFitResidual(a, b), 2e-3) << "frame " << k << " instance " << id;
      // On the same agent at t+1: near that agent's own returns in frame t+1.
      // The returns at t+1 sample the surface at other ray positions, so the allowed gap grows
      // with the beam spacing (16 beams over 30°: 0.035 rad) at the agent's range.
      if (next_instance.defined()) {
        const torch::Tensor own = next_world.index({next_instance == id});
        if (own.size(0) >= 4) {
          const double gap = std::get<0>(torch::cdist(b, own).min(1)).median().item<double>();
          const double range = f.points.index({mask}).norm(2, 1).mean().item<double>();
          EXPECT_LT(gap, 0.2 + 0.05 * range)
              << "frame " << k << " instance " << id << " at " << range << " m";
        }
      }
      moving += (b - a).norm(2, 1).mean().item<double>() > 0.05;
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(moving, 10);
}

TEST_F(SynthTest, CategoriesGroundAndEvalMaskAreConsistent) {
  const Frame& f = frames_->front();
  const torch::Tensor agent = f.instance_id > 0;
  EXPECT_TRUE(torch::equal(agent, f.flow_category > 0));  // every agent has an AV2 class
  std::set<int> classes;
  for (int64_t i = 0; i < f.size(); ++i) classes.insert(f.flow_category[i].item<int>());
  EXPECT_GE(classes.size(), 3u);
  for (int c : classes)
    EXPECT_TRUE(c == 0 || c == 4 || c == 6 || c == 7 || c == 17 || c == 19 || c == 25 || c == 26 ||
                c == 27)
        << c;
  EXPECT_FALSE((f.eval_mask & f.ground_mask).any().item<bool>());
  const double ground = f.ground_mask.to(torch::kFloat64).mean().item<double>();
  EXPECT_GT(ground, 0.2);
  EXPECT_LT(ground, 0.9);
}

TEST(Synth, DeterministicPerSeedAndPresetsAreChecked) {
  const SynthPreset p = SynthPresetNamed("smoke");
  const auto a = GenerateSynthScene(p, 3, 1, 3), b = GenerateSynthScene(p, 3, 1, 3),
             c = GenerateSynthScene(p, 4, 1, 3);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_TRUE(torch::equal(a[1].points, b[1].points));
  EXPECT_TRUE(torch::equal(a[1].flow, b[1].flow));
  EXPECT_FALSE(a[1].points.size(0) == c[1].points.size(0) &&
               torch::equal(a[1].points, c[1].points));
  try {
    SynthPresetNamed("av3");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "(did you mean 'av2'?); presets: av2, waymo, nuscenes, cpu, smoke"),
              std::string::npos);
  }
  EXPECT_EQ(SynthPresetNamed("av2").lidars.size(), 2u);
}

TEST(Synth, ScenesRoundTripThroughTheH5Layout) {
  const auto frames = GenerateSynthScene(SynthPresetNamed("smoke"), 5, 0, 3);
  const auto path = (std::filesystem::temp_directory_path() /
                     ("teflow_synth_" + std::to_string(getpid()) + ".h5"))
                        .string();
  WriteH5Scene(path, frames);
  const H5Scene scene(path);
  ASSERT_EQ(scene.size(), 3);
  const Frame back = scene.Read(0);
  EXPECT_TRUE(torch::equal(back.points, frames[0].points));
  EXPECT_TRUE(torch::equal(back.flow, frames[0].flow));
  EXPECT_TRUE(torch::equal(back.instance_id, frames[0].instance_id));
  EXPECT_TRUE(torch::equal(back.eval_mask, frames[0].eval_mask));
  EXPECT_TRUE(back.extra.count("synth_hit"));
  std::filesystem::remove(path);
}

// Distant returns fall off as (falloff_range / range)²: the same world with and without it keeps
// the near points and thins the far ones by at least that factor.
TEST(Synth, DistantReturnsFallOffWithTheSquareOfTheRange) {
  SynthPreset off = SynthPresetNamed("cpu");
  off.falloff_range = 0.0;
  SynthPreset on = off;
  on.falloff_range = 15.0;
  auto count = [](const SynthPreset& preset, double from, double to) {
    const Frame f = GenerateSynthScene(preset, 11, 0, 1).at(0);
    const torch::Tensor p = f.points.to(torch::kFloat64);
    const torch::Tensor r = torch::hypot(p.select(1, 0), p.select(1, 1));
    return (r.ge(from) & r.lt(to)).sum().item<double>();
  };
  const double near_off = count(off, 0, 12), near_on = count(on, 0, 12);
  ASSERT_GT(near_off, 1000);
  EXPECT_NEAR(near_on / near_off, 1.0, 0.03);  // within 15 m nothing is thinned
  const double far_off = count(off, 30, 60), far_on = count(on, 30, 60);
  ASSERT_GT(far_off, 200);
  // Beyond 30 m at most (15 / 30)² = 0.25 of the returns are kept; binomial slack.
  EXPECT_LT(far_on / far_off, 0.25 + 3 * std::sqrt(0.25 * 0.75 / far_off));
  EXPECT_GT(far_on / far_off, 0.03);  // (15 / 60)² = 0.06 at the far end of the bin
}

}  // namespace
}  // namespace teflow
