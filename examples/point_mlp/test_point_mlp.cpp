// backbone/point_mlp (the worked example of docs/writing-a-plugin.md): the framework's backbone
// conformance suite in one line, its parameter count and its option errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke = "{width: 16, point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("point_mlp", yaml);
}

// Gradients reach every parameter, zero residual outside the grid, determinism and save/load,
// the ShapeError naming a missing frame (teflow/testing/backbone_conformance.hpp).
TEFLOW_BACKBONE_CONFORMANCE(PointMlp, "point_mlp", kSmoke, {})

TEST(PointMlp, ParametersAndNeeds) {
  int64_t n = 0;
  for (const auto& p : Make(kSmoke)->parameters()) n += p.numel();
  EXPECT_EQ(n, (7 * 16 + 16) + (16 * 16 + 16) + (16 * 3 + 3));  // three linear layers
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
}

TEST(PointMlp, ClearErrors) {
  EXPECT_THROW(Make("{width: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{point_cloud_range: [1, 2, 3]}"), teflow::ConfigError);
}

}  // namespace
