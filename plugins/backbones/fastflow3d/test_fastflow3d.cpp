// backbone/fastflow3d: the reference parameter count, the conformance suite (gradients from real
// windows, zero residuals outside the grid, save/load, a missing frame named), a few supervised
// steps on a smoke scene beating zero flow on its moving points, and clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke =
    "{voxel_size: [0.6, 0.6, 6.0], point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0], "
    "feature_channels: 4, widths: [4, 8, 8], depths: [1, 2, 1]}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("fastflow3d", yaml);
}

TEST(FastFlow3D, ReferenceParameterCount) {
  // The pillar feature net 9·32 + 2·32 = 352, the U-Net 6,810,944 (the reference's, test_nn), the
  // decoder Linear(3→128) 512 + Linear(256→32) 8,224 + Linear(32→3) 99.
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{}")), 352 + 6810944 + 512 + 8224 + 99);
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
}

// A convolution's bias right before a batch norm gets exactly zero gradient.
TEFLOW_BACKBONE_CONFORMANCE(FastFlow3D, "fastflow3d", kSmoke, {".conv.bias"})

TEST(FastFlow3D, AFewSupervisedStepsBeatZeroFlowOnASmokeScene) {
  torch::manual_seed(5);
  auto model = Make(kSmoke);
  const auto [zero, trained] = teflow::testing::SupervisedStepsOnASmokeScene(*model, 40);
  EXPECT_LT(trained, 0.7 * zero) << "zero flow " << zero << ", trained " << trained;
}

TEST(FastFlow3D, ClearErrors) {
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 0.2]}"), teflow::ConfigError);  // not pillars
  EXPECT_THROW(
      Make("{voxel_size: [0.3, 0.3, 6.0], point_cloud_range: [-3.0, -3.0, -3.0, 3.0, 3.0, 3.0]}"),
      teflow::ConfigError);  // 20 pillars: not a multiple of 8
  EXPECT_THROW(Make("{widths: [4, 8]}"), teflow::ConfigError);
  EXPECT_THROW(Make("{feature_channels: 0}"), teflow::ConfigError);
  try {
    Make("{voxel_size: [0.2, 0.2, 0.2]}");
  } catch (const teflow::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("backbone/fastflow3d"), std::string::npos) << e.what();
  }
}

}  // namespace
