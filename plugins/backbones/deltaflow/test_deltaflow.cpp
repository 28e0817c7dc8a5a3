// backbone/deltaflow: the Δ scheme by hand, the reference parameter counts, gradients reaching
// every parameter from windows of a synthetic scene, zero residuals outside the grid, save/load,
// and clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "delta_scheme.hpp"
#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/sparse_conv.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

const char* kSmoke =
    "{num_frames: 5, voxel_size: [0.6, 0.6, 0.375], point_cloud_range: [-19.2, -19.2, -3.0, 19.2, "
    "19.2, 3.0], "
    "planes: [4, 8, 8, 8, 8, 8, 8, 8, 8, 4]}";

std::shared_ptr<teflow::Backbone> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Backbone>("deltaflow", yaml);
}

TEST(DeltaFlow, ReferenceParameterCounts) {
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{}")),
            19938339);  // reference §7: TeFlow/DeltaFlow default
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{num_layer: [1, 1, 1, 1, 1, 1, 1, 1, 1]}")),
            10575715);
  EXPECT_EQ(teflow::testing::ParameterCount(*Make("{num_layer: [2, 3, 4, 6, 2, 2, 2, 2, 2]}")),
            42063395);  // "MinkUNet34"
  EXPECT_EQ(Make("{}")->Needs().frames, (std::vector<int>{1, -1, -2, -3}));
}

// A bias right before a batch norm (the 1×1 shortcuts) has an exactly-zero gradient in training.
const std::vector<std::string> kZeroGradients = {"shortcut.bias"};
TEFLOW_BACKBONE_CONFORMANCE(DeltaFlow, "deltaflow", kSmoke, kZeroGradients)

// The CPU paths of this wave (fused sparse convolutions, fused BN + ReLU) against the previous
// ones (per-offset gather–GEMM–scatter convolutions, LibTorch's batch norm, add and ReLU): 20 Adam
// steps from the same parameters on the same two `cpu`-preset windows at the `cpu` profile's grid
// and widths. Float tolerance is measured in the same test: the previous paths alone, run on 1 and
// on 2 threads (which only changes the order of LibTorch's float sums), already differ within 20
// steps (LibTorch's float batch norm drifts in its weight gradients at these site counts,
// tests/nn/test_batch_norm_relu.cpp; a ReLU whose input is within rounding of 0 flips with any
// change of order). The fused paths must stay within twice that spread at every step, and give
// the first loss to 1e-5.
std::vector<double> TwentyStepLosses(bool fused) {
  teflow::sparse::SetCpuConvBackend(fused ? teflow::sparse::ConvBackend::kCpuFused
                                          : teflow::sparse::ConvBackend::kCpuGemm);
  teflow::sparse::SetFusedNormalisation(fused);
  torch::manual_seed(4);
  auto model = Make(
      "{num_frames: 5, voxel_size: [0.3, 0.3, 0.3], point_cloud_range: [-38.4, -38.4, -3.0, "
      "38.4, 38.4, 3.0], planes: [8, 16, 32, 32, 32, 32, 32, 32, 16, 8]}");
  model->train();
  const teflow::InMemoryScene scene(
      "synth", teflow::GenerateSynthScene(teflow::SynthPresetNamed("cpu"), 7, 0, 6));
  teflow::WindowOptions wo;
  wo.history(3).remove_ground(true);
  teflow::Batch batch;
  for (int64_t t : {3, 4}) batch.windows.push_back(teflow::BuildWindow(scene, t, wo));
  torch::manual_seed(5);
  std::vector<torch::Tensor> goal;
  for (const auto& w : batch.windows) goal.push_back(torch::randn({w.points.size(0), 3}) * 0.2);
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(2e-3));
  std::vector<double> losses;
  for (int step = 0; step < 20; ++step) {
    adam.zero_grad();
    const auto flow = model->Forward(batch);
    torch::Tensor loss = (flow[0] - goal[0]).pow(2).mean() + (flow[1] - goal[1]).pow(2).mean();
    loss.backward();
    adam.step();
    losses.push_back(loss.item<double>());
  }
  teflow::sparse::SetCpuConvBackend(teflow::sparse::ConvBackend::kCpuFused);
  teflow::sparse::SetFusedNormalisation(true);
  return losses;
}

TEST(DeltaFlow, TwentyTrainingStepsGiveTheSameLossesOnTheFusedAndThePreviousCpuPaths) {
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  const std::vector<double> before_1 = TwentyStepLosses(false);
  at::set_num_threads(2);
  const std::vector<double> before_2 = TwentyStepLosses(false);
  const std::vector<double> after = TwentyStepLosses(true);
  at::set_num_threads(threads);
  double spread = 0, gap = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    spread = std::max(spread, std::abs(before_2[i] - before_1[i]) / before_1[i]);
    gap = std::max(gap, std::abs(after[i] - before_2[i]) / before_2[i]);
  }
  std::printf(
      "20 Adam steps: previous paths on 1 vs 2 threads differ by up to %.2g of the loss, "
      "fused vs previous by %.2g (loss %.4f -> %.4f)\n",
      spread,
      gap,
      after.front(),
      after.back());
  EXPECT_NEAR(after[0], before_2[0], 1e-5 * before_2[0]);
  EXPECT_LE(gap, 2.0 * spread + 1e-4);
  EXPECT_LT(after.back(), 0.5 * after.front());  // it trains
}

TEST(DeltaFlow, ClearErrors) {
  EXPECT_THROW(Make("{planes: [16, 32]}"), teflow::ConfigError);
  EXPECT_THROW(Make("{voxel_size: [0.7, 0.15, 0.15]}"),
               teflow::ConfigError);  // 76.8 / 0.7 is not whole
  EXPECT_THROW(Make("{voxel_size: [0.6, 0.6, 0.6]}"), teflow::ConfigError);  // z: 10 voxels < 16
}

}  // namespace

namespace {

teflow::sparse::EncodedFrame Voxels(std::vector<int32_t> xyz, std::vector<float> feature) {
  teflow::sparse::EncodedFrame f;
  const auto v = static_cast<int64_t>(feature.size());
  f.voxel_coords = torch::tensor(xyz, torch::kInt32).view({v, 3});
  f.voxel_features = torch::tensor(feature).view({v, 1});
  return f;
}

TEST(DeltaScheme, HandComputedUnionAndDecay) {
  // Voxels A = (0,0,0), B = (1,0,0), C = (0,2,0). t+1 has A, B; t has B, C; t−1 has A.
  const auto next = Voxels({0, 0, 0, 1, 0, 0}, {1.0f, 2.0f});
  const auto t0 = Voxels({1, 0, 0, 0, 2, 0}, {5.0f, 7.0f});
  const auto t1 = Voxels({0, 0, 0}, {3.0f});
  const auto d = teflow::sparse::ComputeDelta(next, {t0, t1}, 0.5);
  ASSERT_EQ(d.coords.size(0), 3);
  EXPECT_TRUE(
      d.coords.equal(torch::tensor({0, 0, 0, 1, 0, 0, 0, 2, 0}, torch::kInt32).view({3, 3})));
  // Δ = (1/2) [ (F1 − F_t) + 0.5 (F1 − F_{t−1}) ]
  EXPECT_NEAR(d.features[0][0].item<double>(), 0.5 * ((1 - 0) + 0.5 * (1 - 3)), 1e-6);  // A
  EXPECT_NEAR(d.features[1][0].item<double>(), 0.5 * ((2 - 5) + 0.5 * (2 - 0)), 1e-6);  // B
  EXPECT_NEAR(d.features[2][0].item<double>(), 0.5 * ((0 - 7) + 0.5 * (0 - 0)), 1e-6);  // C
  EXPECT_TRUE(d.frame_rows[0].equal(torch::tensor({1, 2}, torch::kInt64)));
  EXPECT_TRUE(d.frame_rows[1].equal(torch::tensor({0}, torch::kInt64)));
}

}  // namespace
