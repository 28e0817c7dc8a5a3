// backbone/point_mlp (the worked example of docs/writing-a-plugin.md): the framework's backbone
// conformance checks, its parameter count and its option errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke = "{width: 16, point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Backbone>("point_mlp",
                                                             teflow::ParseYaml(yaml, "test.yaml"));
}

teflow::Batch Windows() { return teflow::testing::SynthWindows(0); }  // frames t and t+1

TEST(PointMlp, ParametersAndNeeds) {
  int64_t n = 0;
  for (const auto& p : Make(kSmoke)->parameters()) n += p.numel();
  EXPECT_EQ(n, (7 * 16 + 16) + (16 * 16 + 16) + (16 * 3 + 3));  // three linear layers
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
}

TEST(PointMlp, Conformance) {
  torch::manual_seed(1);
  auto model = Make(kSmoke);
  teflow::testing::ExpectGradientsReachEveryParameter(*model, Windows());
  teflow::testing::ExpectZeroResidualOutside(
      *model, Windows(), {-19.2, -19.2, -3.0, 19.2, 19.2, 3.0});
  torch::manual_seed(2);
  auto other = Make(kSmoke);
  teflow::testing::ExpectDeterministicSaveLoad(*model, *other, Windows());
  teflow::testing::ExpectMissingFrameNamed(*model, Windows());  // t+1
}

TEST(PointMlp, ClearErrors) {
  EXPECT_THROW(Make("{width: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{point_cloud_range: [1, 2, 3]}"), teflow::ConfigError);
}

}  // namespace
