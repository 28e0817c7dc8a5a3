// segmenter/ground_truth: on a hand-built scene (an object moving 0.3 m/frame while the ego drives,
// a slow object under the threshold, ground, an invalid flow) and on a synthetic scene, where its
// clusters must be exactly the instance ids of the points moving in the ground truth.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"

namespace {

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Segmenter>("ground_truth",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

TEST(GroundTruthSegmenter, IsAnOracleProducingTheLabelChainsFields) {
  auto s = Make("{}");
  EXPECT_TRUE(s->Consumes().empty());
  EXPECT_EQ(s->Produces(), (std::vector<std::string>{"dufo", "dufocluster"}));
  EXPECT_TRUE(teflow::Registry::Global().Find("segmenter", "ground_truth").info.oracle);
}

// Ego moves +1 m/frame along x (poses), so the pose flow of every point is (−1, 0, 0) in the sensor
// frame. Points 0–2: instance 7, absolute flow (−1, 0.3, 0) → residual 0.3: dynamic. Points 3–4:
// instance 9, residual 0.02: static. Point 5: instance 7 but flow_is_valid false. Point 6: ground,
// instance 7, moving. Frame 1 has no flow (the last frame).
TEST(GroundTruthSegmenter, HandBuiltScene) {
  std::vector<teflow::Frame> frames(2);
  for (int i = 0; i < 2; ++i) {
    teflow::Frame& f = frames[static_cast<std::size_t>(i)];
    f.scene = "hand";
    f.key = std::to_string(i);
    f.points = torch::tensor({{5.f, 0.f, 0.5f},
                              {5.5f, 0.f, 0.5f},
                              {6.f, 0.f, 0.5f},
                              {-4.f, 2.f, 0.5f},
                              {-4.f, 2.5f, 0.5f},
                              {5.f, 1.f, 0.5f},
                              {5.f, 0.f, 0.f}});
    f.pose = torch::eye(4, torch::kFloat64);
    f.pose[0][3] = static_cast<double>(i);
    f.instance_id = torch::tensor({7, 7, 7, 9, 9, 7, 7}, torch::kInt16);
    f.ground_mask = torch::tensor({0, 0, 0, 0, 0, 0, 1}, torch::kBool);
  }
  frames[0].flow = torch::tensor({{-1.f, 0.3f, 0.f},
                                  {-1.f, 0.3f, 0.f},
                                  {-1.f, 0.3f, 0.f},
                                  {-1.f, 0.02f, 0.f},
                                  {-1.f, 0.02f, 0.f},
                                  {-1.f, 0.3f, 0.f},
                                  {-1.f, 0.3f, 0.f}});
  frames[0].flow_is_valid = torch::tensor({1, 1, 1, 1, 1, 0, 1}, torch::kBool);
  const teflow::InMemoryScene scene("hand", frames);
  teflow::SceneLabels labels(2);
  Make("{}")->Label(scene, labels, {});
  const torch::Tensor dufo0 = labels.At(0, "dufo"), cluster0 = labels.At(0, "dufocluster");
  ASSERT_EQ(dufo0.scalar_type(), torch::kUInt8);
  ASSERT_EQ(cluster0.scalar_type(), torch::kInt16);
  EXPECT_TRUE(torch::equal(dufo0, torch::tensor({1, 1, 1, 0, 0, 0, 0}, torch::kUInt8)));
  EXPECT_TRUE(torch::equal(cluster0, torch::tensor({7, 7, 7, 0, 0, 0, 0}, torch::kInt16)));
  // The last frame: instance 7 was dynamic before, so its non-ground points are (validity unknown).
  EXPECT_TRUE(
      torch::equal(labels.At(1, "dufo"), torch::tensor({1, 1, 1, 0, 0, 1, 0}, torch::kUInt8)));
  teflow::SceneLabels still(2);
  Make("{last_frame: static}")->Label(scene, still, {});
  EXPECT_EQ(still.At(1, "dufo").sum().item<int64_t>(), 0);
  // A higher threshold makes the 0.3 m/frame object static; min_cluster_points drops small
  // clusters.
  teflow::SceneLabels high(2), small(2);
  Make("{dynamic_threshold: 0.5}")->Label(scene, high, {});
  EXPECT_EQ(high.At(0, "dufo").sum().item<int64_t>(), 0);
  Make("{min_cluster_points: 4}")->Label(scene, small, {});
  EXPECT_EQ(small.At(0, "dufo").sum().item<int64_t>(), 3);
  EXPECT_EQ(small.At(0, "dufocluster").abs().sum().item<int64_t>(), 0);
}

TEST(GroundTruthSegmenter, ReproducesTheInstanceIdsOfMovingPointsOnASyntheticScene) {
  const std::vector<teflow::Frame> frames =
      teflow::GenerateSynthScene(teflow::SynthPresetNamed("smoke"), 42069, 0, 6);
  const teflow::InMemoryScene scene("synth", frames);
  teflow::SceneLabels labels(scene.size());
  Make("{}")->Label(scene, labels, {});
  int64_t dynamic_points = 0;
  for (int64_t i = 0; i + 1 < scene.size(); ++i) {
    const teflow::Frame& f = frames[static_cast<std::size_t>(i)];
    const torch::Tensor residual =
        f.flow - teflow::PoseFlow(f.points, f.pose, frames[static_cast<std::size_t>(i + 1)].pose);
    const torch::Tensor moving =
        (residual.norm(2, 1) >= 0.05) & f.ground_mask.logical_not() & f.flow_is_valid;
    const torch::Tensor dufo = labels.At(i, "dufo").to(torch::kBool);
    EXPECT_TRUE(torch::equal(dufo, moving)) << "frame " << i;
    const torch::Tensor expected = torch::where(
        moving, f.instance_id.to(torch::kInt64), torch::zeros({f.size()}, torch::kInt64));
    EXPECT_TRUE(torch::equal(labels.At(i, "dufocluster").to(torch::kInt64), expected))
        << "frame " << i;
    dynamic_points += moving.sum().item<int64_t>();
  }
  EXPECT_GT(dynamic_points, 100);  // the scene has moving agents: the comparison is not vacuous
}

}  // namespace
