// backbone/semanticflow: the reference parameter count, the instance masks (per point, rows summing
// to 1, the constant background outside the grid, gradients reaching the mask head through them),
// the conformance suite, a few supervised steps beating zero flow on a smoke scene, and clear
// errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke =
    "{num_iters: 2, instance_slots: 8, voxel_size: [0.6, 0.6, 6.0], point_cloud_range: [-19.2, "
    "-19.2, -3.0, 19.2, 19.2, 3.0], feature_channels: 4, widths: [4, 8, 8], depths: [1, 2, 1]}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("semanticflow", yaml);
}

TEST(SemanticFlow, ReferenceParameterCount) {
  // DeFlow's 6,891,939 (test_deflow: the pillar feature net 352, the U-Net 6,810,944, the GRU
  // decoder 80,643) and the reference's classifier_decoder Linear(192 → 64): 192·64 + 64 = 12,352,
  // counted by hand from MaskConvGRUDecoder(64, 4, 64); the GRU steps add no parameter.
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{}")), 6891939 + 12352);
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{num_iters: 2}")), 6891939 + 12352);
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
  EXPECT_EQ(Make("{}")->ExtraOutputNames(), (std::vector<std::string>{"instance_masks"}));
}

TEST(SemanticFlow, InstanceMasksArePerPointProbabilitiesAndBackgroundOutsideTheGrid) {
  torch::manual_seed(4);
  auto model = Make(kSmoke);
  const teflow::Batch batch = teflow::testing::SynthWindows(0);
  model->eval();
  const teflow::BackboneOutputs out = model->ForwardWithExtras(batch);
  const auto& masks = teflow::ExtraOutput(out.extras, "instance_masks", batch, "test");
  const std::vector<double> range = model->Needs().range;
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const torch::Tensor p = batch.windows[s].points;
    ASSERT_EQ(masks[s].sizes(), (std::vector<int64_t>{p.size(0), 8}));
    EXPECT_TRUE(torch::allclose(masks[s].sum(1), torch::ones({p.size(0)}), 1e-5, 1e-5));
    EXPECT_GE(masks[s].min().item<double>(), 0.0);
    torch::Tensor outside = torch::zeros({p.size(0)}, torch::kBool);
    for (int a = 0; a < 3; ++a)
      outside |= (p.select(1, a) < range[a]) | (p.select(1, a) >= range[a + 3]);
    ASSERT_GT(outside.sum().item<int64_t>(), 0);
    ASSERT_GT((~outside).sum().item<int64_t>(), 0);
    const torch::Tensor out_rows = masks[s].index({outside});
    EXPECT_EQ(out_rows.select(1, 0).min().item<double>(), 1.0);
    EXPECT_EQ(out_rows.narrow(1, 1, 7).abs().max().item<double>(), 0.0);
    // Inside the grid the head's softmax: no row is the exact one-hot background.
    EXPECT_LT(masks[s].index({~outside}).select(1, 0).max().item<double>(), 1.0);
  }
}

TEST(SemanticFlow, ALossOnTheMasksAloneTrainsTheMaskHeadAndTheTrunk) {
  torch::manual_seed(4);
  auto model = Make(kSmoke);
  const teflow::Batch batch = teflow::testing::SynthWindows(0);
  model->train();
  model->zero_grad();
  const teflow::BackboneOutputs out = model->ForwardWithExtras(batch);
  out.extras.at("instance_masks")[0].select(1, 1).sum().backward();
  for (const auto& item : model->named_parameters()) {
    const torch::Tensor g = item.value().grad();
    const std::string& key = item.key();
    const bool flow_head = key.rfind("hidden.", 0) == 0 || key.rfind("output.", 0) == 0;
    if (flow_head) {
      EXPECT_TRUE(!g.defined() || g.abs().max().item<double>() == 0.0) << key;
    } else if (key.rfind("classifier.", 0) == 0 || key.rfind("update.", 0) == 0) {
      ASSERT_TRUE(g.defined()) << key;
      EXPECT_GT(g.abs().max().item<double>(), 0.0) << key;
    }
  }
}

// A convolution's bias right before a batch norm gets exactly zero gradient.
TEFLOW_BACKBONE_CONFORMANCE(SemanticFlow, "semanticflow", kSmoke, {".conv.bias"})

TEST(SemanticFlow, AFewSupervisedStepsBeatZeroFlowOnASmokeScene) {
  torch::manual_seed(5);
  auto model = Make(kSmoke);
  const auto [zero, trained] = teflow::testing::SupervisedStepsOnASmokeScene(*model, 40);
  EXPECT_LT(trained, 0.7 * zero) << "zero flow " << zero << ", trained " << trained;
}

TEST(SemanticFlow, ClearErrors) {
  EXPECT_THROW(Make("{instance_slots: 1}"), teflow::ConfigError);
  EXPECT_THROW(Make("{num_iters: 0}"), teflow::ConfigError);
  EXPECT_THROW(Make("{frames: 3}"), teflow::ConfigError);  // no such key: DeFlow++ is not a mode
  EXPECT_THROW(Make("{voxel_size: [0.2, 0.2, 0.2]}"), teflow::ConfigError);  // not pillars
}

}  // namespace
