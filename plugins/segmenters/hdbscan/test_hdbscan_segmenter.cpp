// segmenter/hdbscan on an in-memory scene: dynamic points clustered into dufocluster (labels + 1),
// the min_points guard, the non_ground input, and a missing dufo label.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"

namespace {

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Segmenter>("hdbscan",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

teflow::Frame TwoObjectsAndGround(int seed) {
  torch::manual_seed(seed);
  teflow::Frame f;
  f.scene = "s";
  f.key = std::to_string(seed);
  const torch::Tensor a = torch::randn({40, 3}) * 0.2 + torch::tensor({5.f, 0.f, 0.5f});
  const torch::Tensor b = torch::randn({40, 3}) * 0.2 + torch::tensor({-6.f, 3.f, 0.5f});
  const torch::Tensor ground =
      torch::rand({100, 3}) * torch::tensor({30.f, 30.f, 0.f}) - torch::tensor({15.f, 15.f, 0.f});
  f.points = torch::cat({a, b, ground});
  f.pose = torch::eye(4, torch::kFloat64);
  f.ground_mask = torch::cat({torch::zeros({80}, torch::kBool), torch::ones({100}, torch::kBool)});
  return f;
}

TEST(HdbscanSegmenter, ClustersDynamicPointsIntoDufocluster) {
  auto s = Make("{}");
  EXPECT_EQ(s->Consumes(), std::vector<std::string>{"dufo"});
  EXPECT_EQ(s->Produces(), std::vector<std::string>{"dufocluster"});
  teflow::InMemoryScene scene("s", {TwoObjectsAndGround(1), TwoObjectsAndGround(2)});
  teflow::SceneLabels labels(2);
  // Frame 0: both objects dynamic. Frame 1: only 10 dynamic points (< min_points 20).
  labels.frames[0]["dufo"] =
      torch::cat({torch::ones({80}, torch::kUInt8), torch::zeros({100}, torch::kUInt8)});
  labels.frames[1]["dufo"] =
      torch::cat({torch::ones({10}, torch::kUInt8), torch::zeros({170}, torch::kUInt8)});
  int64_t progress = 0;
  teflow::SegmenterContext context;
  context.progress = [&](int64_t done, int64_t total) { progress = done * 100 + total; };
  s->Label(scene, labels, context);
  const torch::Tensor c0 = labels.At(0, "dufocluster");
  ASSERT_EQ(c0.scalar_type(), torch::kInt16);
  EXPECT_TRUE((c0.slice(0, 0, 40) == c0[0]).all().item<bool>());
  EXPECT_TRUE((c0.slice(0, 40, 80) == c0[40]).all().item<bool>());
  EXPECT_GE(c0[0].item<int16_t>(), 1);  // clusters are >= 1, 0 is noise / not dynamic
  EXPECT_GE(c0[40].item<int16_t>(), 1);
  EXPECT_NE(c0[0].item<int16_t>(), c0[40].item<int16_t>());
  EXPECT_TRUE((c0.slice(0, 80) == 0).all().item<bool>());
  EXPECT_TRUE((labels.At(1, "dufocluster") == 0).all().item<bool>());  // the min_points guard
  EXPECT_EQ(progress, 202);
}

TEST(HdbscanSegmenter, NonGroundInputAndErrors) {
  auto s = Make("{input: non_ground, alpha: 1.1}");
  EXPECT_EQ(s->Produces(), std::vector<std::string>{"cluster"});
  teflow::InMemoryScene scene("s", {TwoObjectsAndGround(3)});
  teflow::SceneLabels labels(1);
  s->Label(scene, labels, {});
  const torch::Tensor c = labels.At(0, "cluster");
  EXPECT_TRUE((c.slice(0, 80) == 0).all().item<bool>());  // ground is never clustered
  EXPECT_GE(c.slice(0, 0, 80).max().item<int16_t>(), 2);
  // The dynamic input without an earlier dufo label names what is missing.
  teflow::SceneLabels empty(1);
  try {
    Make("{}")->Label(scene, empty, {});
    FAIL() << "no exception";
  } catch (const teflow::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no label 'dufo'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Make("{input: everything}"), teflow::ConfigError);
  EXPECT_THROW(Make("{min_cluster_size: 1}"), teflow::ConfigError);
}

}  // namespace
