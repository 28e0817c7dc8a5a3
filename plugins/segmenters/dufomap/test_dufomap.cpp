// segmenter/dufomap through its plugin interface: a hand-built wall-and-box scene (the box stands
// where the first scan saw through), a static scene, a one-frame scene, ground forced static, and
// static/dynamic accuracy on a synthetic scene with ground truth.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"

namespace {

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Segmenter>("dufomap",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

// A wall at x = 10 m (y in [-4, 4], z in [-1.5, 2.5], 4 cm grid) seen from the origin, and
// optionally a 1 m box face at x = 5 m in front of it (which hides part of the wall).
torch::Tensor WallAndBox(bool box) {
  std::vector<float> xyz;
  for (float y = -4.f; y <= 4.f; y += 0.04f) {
    for (float z = -1.5f; z <= 2.5f; z += 0.04f) {
      const bool hidden =
          box && std::abs(y / 10.f) < 0.5f / 5.f && z / 10.f > 0.f && z / 10.f < 1.f / 5.f;
      if (!hidden) xyz.insert(xyz.end(), {10.f, y, z});
    }
  }
  if (box) {
    for (float y = -0.5f; y <= 0.5f; y += 0.02f)
      for (float z = 0.f; z <= 1.f; z += 0.02f) xyz.insert(xyz.end(), {5.f, y, z});
  }
  return torch::from_blob(xyz.data(), {static_cast<int64_t>(xyz.size() / 3), 3}, torch::kFloat32)
      .clone();
}

teflow::Frame Frame(const torch::Tensor& points, int index) {
  teflow::Frame f;
  f.scene = "wall";
  f.key = std::to_string(index);
  f.points = points;
  f.pose = torch::eye(4, torch::kFloat64);
  return f;
}

TEST(Dufomap, SpaceSeenThroughEarlierIsDynamicLater) {
  auto d = Make("{}");
  EXPECT_EQ(d->Produces(), std::vector<std::string>{"dufo"});
  const torch::Tensor empty_view = WallAndBox(false), with_box = WallAndBox(true);
  teflow::InMemoryScene scene("wall", {Frame(empty_view, 0), Frame(with_box, 1)});
  teflow::SceneLabels labels(2);
  d->Label(scene, labels, {});
  const torch::Tensor l1 = labels.At(1, "dufo");
  ASSERT_EQ(l1.scalar_type(), torch::kUInt8);
  const torch::Tensor on_box = with_box.select(1, 0) < 6.f;
  const double box_dynamic = l1.index({on_box}).to(torch::kDouble).mean().item<double>();
  const double wall_dynamic = l1.index({~on_box}).to(torch::kDouble).mean().item<double>();
  EXPECT_GT(box_dynamic, 0.9) << "the box stands in space frame 0 observed empty";
  EXPECT_EQ(wall_dynamic, 0.0);
  EXPECT_EQ(labels.At(0, "dufo").sum().item<int64_t>(), 0);  // the wall is static in frame 0 too
  // Ground points are never dynamic; rays that pass through every other scan's hits are.
  teflow::Frame grounded = Frame(with_box, 1);
  grounded.ground_mask = on_box.clone();
  teflow::InMemoryScene scene2("wall", {Frame(empty_view, 0), grounded});
  teflow::SceneLabels labels2(2);
  d->Label(scene2, labels2, {});
  EXPECT_EQ(labels2.At(1, "dufo").sum().item<int64_t>(), 0);
}

TEST(Dufomap, StaticAndSingleFrameScenesHaveNoDynamicPoints) {
  auto d = Make("{}");
  const torch::Tensor view = WallAndBox(true);
  // The sensor moves 1 m towards the wall; nothing in the world moves.
  teflow::Frame moved = Frame(view - torch::tensor({1.f, 0.f, 0.f}), 1);
  moved.pose[0][3] = 1.0;
  teflow::InMemoryScene still("still", {Frame(view, 0), moved});
  teflow::SceneLabels labels(2);
  d->Label(still, labels, {});
  EXPECT_EQ(labels.At(0, "dufo").sum().item<int64_t>() + labels.At(1, "dufo").sum().item<int64_t>(),
            0);
  teflow::InMemoryScene one("one", {Frame(view, 0)});
  teflow::SceneLabels single(1);
  d->Label(one, single, {});
  EXPECT_EQ(single.At(0, "dufo").sum().item<int64_t>(), 0);
  EXPECT_THROW(Make("{d_p: 5}"), teflow::ConfigError);
  EXPECT_THROW(Make("{resolution: 0}"), teflow::ConfigError);
}

TEST(Dufomap, AccuracyOnSyntheticScenesWithGroundTruth) {
  // SA = share of GT-static non-ground points labelled static; DA = share of GT-dynamic ones
  // labelled dynamic (|flow - pose flow| >= 0.05 m); frames with a next frame only. The cpu preset
  // (AV2's two lidars at half the beams; the street of generator 3, issue 41), scenes 0-3 of 12
  // frames: measured SA 0.9934, DA 0.6194, the same as `dufomap_quality --preset cpu --scenes 4
  // --frames 12` (DA 81 % within 10 m, 38 % at 10-20 m: slow pedestrians further out are what it
  // misses). One scene is not enough in this world: scene 0 holds only slow pedestrians at
  // 11-21 m and distant cars (DA 0.36). bench/RESULTS.md has every preset; the sparse smoke preset
  // leaves too few rays per voxel for any void at 0.15 m.
  double static_ok = 0, static_n = 0, dynamic_ok = 0, dynamic_n = 0;
  for (int scene_index = 0; scene_index < 4; ++scene_index) {
    const std::vector<teflow::Frame> frames =
        teflow::GenerateSynthScene(teflow::SynthPresetNamed("cpu"), 42069, scene_index, 12);
    teflow::InMemoryScene scene("synth", frames);
    teflow::SceneLabels labels(static_cast<int64_t>(frames.size()));
    Make("{}")->Label(scene, labels, {});
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
      const teflow::Frame& f = frames[i];
      const torch::Tensor pose_flow =
          teflow::TransformPoints(f.points, teflow::RelativePose(f.pose, frames[i + 1].pose)) -
          f.points;
      const torch::Tensor moving = (f.flow - pose_flow).norm(2, 1) >= 0.05;
      const torch::Tensor kept = ~f.ground_mask.to(torch::kBool);
      const torch::Tensor label = labels.At(static_cast<int64_t>(i), "dufo").to(torch::kBool);
      static_ok += (kept & ~moving & ~label).sum().item<double>();
      static_n += (kept & ~moving).sum().item<double>();
      dynamic_ok += (kept & moving & label).sum().item<double>();
      dynamic_n += (kept & moving).sum().item<double>();
    }
  }
  ASSERT_GT(dynamic_n, 100);
  const double sa = static_ok / static_n, da = dynamic_ok / dynamic_n;
  std::printf("synthetic cpu scenes: SA %.4f DA %.4f (%.0f static, %.0f dynamic points)\n",
              sa,
              da,
              static_n,
              dynamic_n);
  EXPECT_GE(sa, 0.99);
  EXPECT_GE(da, 0.55);
}

}  // namespace
