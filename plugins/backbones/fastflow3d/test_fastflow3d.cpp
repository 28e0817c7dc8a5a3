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

int64_t Parameters(const teflow::Backbone& b) {
  int64_t n = 0;
  for (const auto& p : b.parameters()) n += p.numel();
  return n;
}

TEST(FastFlow3D, ReferenceParameterCount) {
  // The pillar feature net 9·32 + 2·32 = 352, the U-Net 6,810,944 (the reference's, test_nn), the
  // decoder Linear(3→128) 512 + Linear(256→32) 8,224 + Linear(32→3) 99.
  EXPECT_EQ(Parameters(*Make("{}")), 352 + 6810944 + 512 + 8224 + 99);
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1}));
}

// A convolution's bias right before a batch norm gets exactly zero gradient.
TEFLOW_BACKBONE_CONFORMANCE(FastFlow3D, "fastflow3d", kSmoke, {".conv.bias"})

TEST(FastFlow3D, AFewSupervisedStepsBeatZeroFlowOnASmokeScene) {
  torch::manual_seed(5);
  auto model = Make(kSmoke);
  const teflow::InMemoryScene scene(
      "synth", teflow::GenerateSynthScene(teflow::SynthPresetNamed("smoke"), 7, 0, 6));
  teflow::WindowOptions options;
  options.with_ground_truth(true);
  teflow::Batch batch;
  for (int64_t t : {3, 4}) batch.windows.push_back(teflow::BuildWindow(scene, t, options));
  auto moving_error = [&] {
    double sum = 0;
    int64_t n = 0;
    const auto flow = model->Forward(batch);
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const teflow::Window& w = batch.windows[s];
      const torch::Tensor moving = w.gt_valid & (w.gt_flow.norm(2, 1) > 0.05);
      sum += (flow[s] - w.gt_flow).norm(2, 1).masked_select(moving).sum().item<double>();
      n += moving.sum().item<int64_t>();
    }
    return sum / static_cast<double>(n);
  };
  double zero = 0;
  int64_t n = 0;
  for (const teflow::Window& w : batch.windows) {
    const torch::Tensor moving = w.gt_valid & (w.gt_flow.norm(2, 1) > 0.05);
    zero += w.gt_flow.norm(2, 1).masked_select(moving).sum().item<double>();
    n += moving.sum().item<int64_t>();
  }
  ASSERT_GT(n, 0);
  zero /= static_cast<double>(n);
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-2));
  model->train();
  for (int step = 0; step < 40; ++step) {
    adam.zero_grad();
    const auto flow = model->Forward(batch);
    torch::Tensor loss = torch::zeros({});
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const teflow::Window& w = batch.windows[s];
      // Moving and static points weigh the same (few points move), as deflowLoss's buckets do.
      const torch::Tensor error = (flow[s] - w.gt_flow).norm(2, 1);
      const torch::Tensor moving = w.gt_valid & (w.gt_flow.norm(2, 1) > 0.05);
      loss = loss + error.masked_select(moving).mean() +
             error.masked_select(w.gt_valid & ~moving).mean();
    }
    loss.backward();
    adam.step();
  }
  // Scored in train mode: the pillar encoder's running statistics (momentum 0.01) need hundreds
  // of steps to settle, so eval mode after 40 would test them, not what the network learned.
  torch::NoGradGuard no_grad;
  const double trained = moving_error();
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
