// backbone/deflow: the reference parameter counts of DeFlow and DeFlow++, the frames each needs,
// the conformance suite on both, a few supervised steps beating zero flow on a smoke scene, and
// clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

#define TEFLOW_DEFLOW_SMOKE(frames)                                                       \
  "{frames: " frames                                                                      \
  ", num_iters: 2, voxel_size: [0.6, 0.6, 6.0], point_cloud_range: [-19.2, -19.2, -3.0, " \
  "19.2, 19.2, 3.0], feature_channels: 4, widths: [4, 8, 8], depths: [1, 2, 1]}"
const char* kSmoke = TEFLOW_DEFLOW_SMOKE("2");
const char* kSmokePlusPlus = TEFLOW_DEFLOW_SMOKE("3");

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("deflow", yaml);
}

TEST(DeFlow, ReferenceParameterCounts) {
  // The pillar feature net 352; the U-Net 6,810,944 (two frames) or 10,083,552 (three), the
  // reference modules' counts (test_nn); the GRU decoder 80,643 (ConvGRUDecoder(64, 4)) or
  // 180,867 (ConvGRUDecoder(96, 2)), counted on the reference's classes in PyTorch.
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{}")), 352 + 6810944 + 80643);
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{frames: 3, num_iters: 2}")),
            352 + 10083552 + 180867);
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
  EXPECT_EQ(Make("{frames: 3}")->Needs().frames, (std::vector<int>{1, -1}));
}

// A convolution's bias right before a batch norm gets exactly zero gradient.
TEFLOW_BACKBONE_CONFORMANCE(DeFlow, "deflow", kSmoke, {".conv.bias"})
TEFLOW_BACKBONE_CONFORMANCE(DeFlowPlusPlus, "deflow", kSmokePlusPlus, {".conv.bias"})

TEST(DeFlow, AFewSupervisedStepsBeatZeroFlowOnASmokeScene) {
  for (const char* yaml : {kSmoke, kSmokePlusPlus}) {
    torch::manual_seed(5);
    auto model = Make(yaml);
    const auto [zero, trained] = teflow::testing::SupervisedStepsOnASmokeScene(*model, 40);
    EXPECT_LT(trained, 0.7 * zero) << yaml << ": zero flow " << zero << ", trained " << trained;
  }
}

TEST(DeFlow, ClearErrors) {
  EXPECT_THROW(Make("{frames: 4}"), teflow::ConfigError);
  EXPECT_THROW(Make("{num_iters: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 0.2]}"), teflow::ConfigError);  // not pillars
  EXPECT_THROW(Make("{depths: [1, 1]}"), teflow::ConfigError);
}

}  // namespace
