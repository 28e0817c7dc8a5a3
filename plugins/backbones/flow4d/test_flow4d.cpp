// backbone/flow4d: the reference parameter count, gradients reaching every parameter from
// windows of a synthetic scene, zero residuals outside the grid, save/load, and clear errors.
#include <sstream>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"

namespace {

const char* kSmoke =
    "{num_frames: 5, voxel_size: [0.6, 0.6, 0.6], point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0], "
    "model_size: 4}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Backbone>("flow4d", teflow::ParseYaml(yaml, "test.yaml"));
}

int64_t Parameters(const teflow::Backbone& b) {
  int64_t n = 0;
  for (const auto& p : b.parameters()) n += p.numel();
  return n;
}

// Two windows (t = 3, 4) of a smoke synthetic scene with 3 past frames, uncropped.
teflow::Batch SynthBatch() {
  static const teflow::InMemoryScene scene("synth", teflow::GenerateSynthScene(teflow::SynthPresetNamed("smoke"), 7, 0, 6));
  teflow::WindowOptions options;
  options.history(3);
  teflow::Batch batch;
  batch.windows = {teflow::BuildWindow(scene, 3, options), teflow::BuildWindow(scene, 4, options)};
  return batch;
}

TEST(Flow4D, ReferenceParameterCounts) {
  EXPECT_EQ(Parameters(*Make("{}")), 4603059);  // reference §7: Flow4D, model_size 16
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1, -1, -2, -3}));
  EXPECT_EQ(Make("{num_frames: 3}")->Needs().frames, (std::vector<int>{1, -1}));
}

TEST(Flow4D, EveryParameterReceivesAGradientFromRealWindows) {
  torch::manual_seed(1);
  auto model = Make(kSmoke);
  model->train();
  const teflow::Batch batch = SynthBatch();
  const auto flow = model->Forward(batch);
  ASSERT_EQ(flow.size(), 2u);
  torch::Tensor loss = torch::zeros({});
  for (std::size_t s = 0; s < flow.size(); ++s) {
    ASSERT_EQ(flow[s].sizes(), batch.windows[s].points.sizes());
    loss = loss + (flow[s] - 0.3).pow(2).sum();
  }
  loss.backward();
  for (const auto& item : model->named_parameters()) {
    const torch::Tensor g = item.value().grad();
    ASSERT_TRUE(g.defined()) << item.key();
    EXPECT_TRUE(torch::isfinite(g).all().item<bool>()) << item.key();
    // Flow4D's convolutions have no bias: every parameter must move.
    EXPECT_GT(g.abs().max().item<double>(), 0.0) << item.key();
  }
}

TEST(Flow4D, PointsOutsideTheGridGetZeroResidual) {
  auto model = Make(kSmoke);
  model->eval();
  const teflow::Batch batch = SynthBatch();
  const auto flow = model->Forward(batch);
  const torch::Tensor p = batch.windows[0].points;
  const torch::Tensor outside = (p.select(1, 0).abs() >= 19.2) | (p.select(1, 1).abs() >= 19.2) |
                                (p.select(1, 2) < -3.0) | (p.select(1, 2) >= 3.0);
  ASSERT_GT(outside.sum().item<int64_t>(), 0);
  EXPECT_EQ(flow[0].index({outside}).abs().max().item<double>(), 0.0);
  EXPECT_GT(flow[0].index({~outside}).abs().max().item<double>(), 0.0);
}

TEST(Flow4D, SaveLoadRoundTripAndDeterminism) {
  torch::manual_seed(2);
  auto a = Make(kSmoke);
  torch::manual_seed(3);
  auto b = Make(kSmoke);
  a->eval();
  b->eval();
  const teflow::Batch batch = SynthBatch();
  const torch::Tensor before = a->Forward(batch)[1];
  EXPECT_TRUE(before.equal(a->Forward(batch)[1]));
  EXPECT_FALSE(before.equal(b->Forward(batch)[1]));
  std::stringstream buffer;
  {
    torch::serialize::OutputArchive archive;
    a->save(archive);
    archive.save_to(buffer);
  }
  torch::serialize::InputArchive archive;
  archive.load_from(buffer);
  b->load(archive);
  EXPECT_TRUE(before.equal(b->Forward(batch)[1]));
}

TEST(Flow4D, ClearErrors) {
  EXPECT_THROW(Make("{model_size: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{voxel_size: [0.7, 0.2, 0.2]}"), teflow::ConfigError);  // 102.4 / 0.7 is not whole
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 1.6]}"), teflow::ConfigError);  // z: 4 voxels < 8
  auto model = Make(kSmoke);
  teflow::Batch batch = SynthBatch();
  batch.windows[0].frames.pop_back();  // drop t−3
  try {
    model->Forward(batch);
    FAIL() << "expected a ShapeError";
  } catch (const teflow::ShapeError& e) {
    EXPECT_NE(std::string(e.what()).find("no frame at offset -3"), std::string::npos) << e.what();
  }
}

}  // namespace
