// backbone/flow4d: the reference parameter count, gradients reaching every parameter from
// windows of a synthetic scene, zero residuals outside the grid, save/load, and clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke =
    "{num_frames: 5, voxel_size: [0.6, 0.6, 0.6], point_cloud_range: [-19.2, -19.2, -3.0, 19.2, "
    "19.2, 3.0], "
    "model_size: 4}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Backbone>("flow4d",
                                                             teflow::ParseYaml(yaml, "test.yaml"));
}

int64_t Parameters(const teflow::Backbone& b) {
  int64_t n = 0;
  for (const auto& p : b.parameters()) n += p.numel();
  return n;
}

teflow::Batch SynthBatch() { return teflow::testing::SynthWindows(3); }

TEST(Flow4D, ReferenceParameterCounts) {
  EXPECT_EQ(Parameters(*Make("{}")), 4603059);  // reference §7: Flow4D, model_size 16
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1, -1, -2, -3}));
  EXPECT_EQ(Make("{num_frames: 3}")->Needs().frames, (std::vector<int>{1, -1}));
}

TEST(Flow4D, EveryParameterReceivesAGradientFromRealWindows) {
  torch::manual_seed(1);
  auto model = Make(kSmoke);
  // Flow4D's convolutions have no bias: every parameter must move.
  teflow::testing::ExpectGradientsReachEveryParameter(*model, SynthBatch(), {});
}

TEST(Flow4D, PointsOutsideTheGridGetZeroResidual) {
  auto model = Make(kSmoke);
  teflow::testing::ExpectZeroResidualOutside(
      *model, SynthBatch(), {-19.2, -19.2, -3.0, 19.2, 19.2, 3.0});
}

TEST(Flow4D, SaveLoadRoundTripAndDeterminism) {
  torch::manual_seed(2);
  auto a = Make(kSmoke);
  torch::manual_seed(3);
  auto b = Make(kSmoke);
  teflow::testing::ExpectDeterministicSaveLoad(*a, *b, SynthBatch());
}

TEST(Flow4D, ClearErrors) {
  EXPECT_THROW(Make("{model_size: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{voxel_size: [0.7, 0.2, 0.2]}"),
               teflow::ConfigError);  // 102.4 / 0.7 is not whole
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 1.6]}"), teflow::ConfigError);  // z: 4 voxels < 8
  auto model = Make(kSmoke);
  teflow::testing::ExpectMissingFrameNamed(*model, SynthBatch());  // t−3
}

}  // namespace
