// segmenter/seflowpp_auto on a hand-built two-frame scene: points 20 m apart, each with a
// counterpart in the other frame at a chosen distance (0, 0.1, 0.5 or 5 m), the second frame's
// pose 100 m ahead (so the ego motion must be compensated). Four clusters whose dufo and nnd
// fractions are (0.1, 0.4), (0.5, 0), (0.1, 0.2) and (0, 1.0): only the first passes
// min > 0.05 and max > 0.30; tau2 = 0.15 lets the third pass too. The last frame looks back.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/data/labelled_scene.hpp"

namespace {

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Segmenter>("seflowpp_auto",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

// Per point: cluster id, dufo, distance to its counterpart in the other frame.
struct PointSpec {
  int cluster;
  bool dufo;
  float shift;
};

std::vector<PointSpec> Specs() {
  std::vector<PointSpec> s;
  const auto add =
      [&](int cluster, int n, int dufo, int marked, float marked_shift, float other_shift) {
        for (int i = 0; i < n; ++i)
          s.push_back({cluster, i < dufo, i < marked ? marked_shift : other_shift});
      };
  add(1, 10, 1, 4, 0.5f, 0.0f);  // r_dufo 0.1, r_nnd 0.4 -> dynamic
  add(2, 10, 5, 0, 0.5f, 0.1f);  // 0.5, 0 (0.1 m is below nnd_min) -> static
  add(3,
      10,
      1,
      2,
      0.5f,
      5.0f);  // 0.1, 0.2 (5 m is beyond nnd_max) -> static (dynamic with tau2 0.15)
  add(4, 10, 0, 10, 0.5f, 0.0f);  // 0, 1 -> static
  add(0, 3, 0, 3, 0.5f, 0.0f);    // not in a cluster: nnd marked, never labelled
  return s;
}

teflow::InMemoryScene TwoFrames() {
  const std::vector<PointSpec> specs = Specs();
  const int64_t n = static_cast<int64_t>(specs.size());
  torch::Tensor p0 = torch::zeros({n, 3}), p1 = torch::zeros({n, 3});
  for (int64_t i = 0; i < n; ++i) {
    p0[i][0] = 20.0f * static_cast<float>(i);
    p1[i][0] = 20.0f * static_cast<float>(i) + specs[static_cast<std::size_t>(i)].shift -
               100.0f;  // frame 1 is 100 m ahead
  }
  std::vector<teflow::Frame> frames(2);
  for (int k = 0; k < 2; ++k) {
    frames[k].scene = "s";
    frames[k].key = std::to_string(k);
    frames[k].points = k == 0 ? p0 : p1;
    frames[k].pose = torch::eye(4, torch::kFloat64);
  }
  frames[1].pose[0][3] = 100.0;
  return teflow::InMemoryScene("s", frames);
}

teflow::SceneLabels InputLabels() {
  const std::vector<PointSpec> specs = Specs();
  teflow::SceneLabels labels(2);
  torch::Tensor dufo = torch::zeros({static_cast<int64_t>(specs.size())}, torch::kUInt8);
  torch::Tensor cluster = torch::zeros({static_cast<int64_t>(specs.size())}, torch::kInt16);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    dufo[static_cast<int64_t>(i)] = specs[i].dufo ? 1 : 0;
    cluster[static_cast<int64_t>(i)] = specs[i].cluster;
  }
  for (auto& f : labels.frames) {
    f["dufo"] = dufo;
    f["cluster"] = cluster;
  }
  return labels;
}

TEST(SeflowppAuto, HandComputedNndAndClusterRatios) {
  const teflow::InMemoryScene scene = TwoFrames();
  teflow::SceneLabels labels = InputLabels();
  Make("{}")->Label(scene, labels, {});
  const std::vector<PointSpec> specs = Specs();
  for (int frame = 0; frame < 2;
       ++frame) {  // frame 1 (the last) measures against frame 0: the same distances
    const torch::Tensor nnd = labels.At(frame, "nnd");
    const torch::Tensor out = labels.At(frame, "seflowpp_auto");
    ASSERT_EQ(nnd.scalar_type(), torch::kUInt8);
    ASSERT_EQ(out.scalar_type(), torch::kInt16);
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const auto at = static_cast<int64_t>(i);
      const bool marked = specs[i].shift > 0.14f && specs[i].shift < 4.4f;
      EXPECT_EQ(nnd[at].item<int>(), marked ? 1 : 0) << "frame " << frame << " point " << i;
      EXPECT_EQ(out[at].item<int>(), specs[i].cluster == 1 ? 1 : 0)
          << "frame " << frame << " point " << i;
    }
  }
  // A lower tau2 lets cluster 3 (max fraction 0.2) in; cluster 2 (min 0) and 4 (min 0) stay out.
  teflow::SceneLabels lower = InputLabels();
  Make("{tau2: 0.15}")->Label(scene, lower, {});
  const torch::Tensor out = lower.At(0, "seflowpp_auto");
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const int expected = specs[i].cluster == 1 || specs[i].cluster == 3 ? specs[i].cluster : 0;
    EXPECT_EQ(out[static_cast<int64_t>(i)].item<int>(), expected) << i;
  }
  // The windows read SeFlow++'s labels instead of dufo / dufocluster when a frame has them.
  teflow::Frame f = scene.Read(0);
  teflow::AttachFrameLabels(f, labels.frames[0]);
  EXPECT_EQ(f.dynamic.sum().item<int64_t>(), 10);
  EXPECT_TRUE(torch::equal(f.cluster, labels.At(0, "seflowpp_auto")));
}

TEST(SeflowppAuto, ErrorsNameTheSceneAndTheMissingLabel) {
  teflow::SceneLabels labels = InputLabels();
  std::vector<teflow::Frame> one = {TwoFrames().Read(0)};
  EXPECT_THROW(Make("{}")->Label(teflow::InMemoryScene("one", one), labels, {}), teflow::DataError);
  teflow::SceneLabels no_cluster(2);
  for (auto& f : no_cluster.frames) f["dufo"] = InputLabels().frames[0].at("dufo");
  try {
    Make("{}")->Label(TwoFrames(), no_cluster, {});
    ADD_FAILURE() << "no exception";
  } catch (const teflow::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("cluster"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Make("{nnd_min: 1, nnd_max: 0.5}"), teflow::ConfigError);
  EXPECT_THROW(Make("{tau1: 1.5}"), teflow::ConfigError);
}

}  // namespace
