// backbone/flow4d: the reference parameter count, gradients reaching every parameter from
// windows of a synthetic scene, zero residuals outside the grid, save/load, and clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke =
    "{num_frames: 5, voxel_size: [0.6, 0.6, 0.6], point_cloud_range: [-19.2, -19.2, -3.0, 19.2, "
    "19.2, 3.0], "
    "model_size: 4}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("flow4d", yaml);
}

TEST(Flow4D, ReferenceParameterCounts) {
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{}")),
            4603059);  // reference §7: Flow4D, model_size 16
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1, -1, -2, -3}));
  EXPECT_EQ(Make("{num_frames: 3}")->Needs().frames, (std::vector<int>{1, -1}));
}

// Flow4D's convolutions have no bias: every parameter must move.
TEFLOW_BACKBONE_CONFORMANCE(Flow4D, "flow4d", kSmoke, {})

TEST(Flow4D, ClearErrors) {
  EXPECT_THROW(Make("{model_size: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{voxel_size: [0.7, 0.2, 0.2]}"),
               teflow::ConfigError);  // 102.4 / 0.7 is not whole
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 1.6]}"), teflow::ConfigError);  // z: 4 voxels < 8
}

}  // namespace
