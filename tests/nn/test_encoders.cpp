// The shared network pieces: the voxel grid, the pillar feature encoder (9-d input by hand, voxel
// means of point features, dropped out-of-grid points; several frames in one pass against one call
// per frame), the point head and the batch norm over active sites.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <limits>

#include "teflow/core/error.hpp"
#include "teflow/nn/pillar_feature_net.hpp"
#include "teflow/nn/point_head.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/voxel_grid.hpp"

namespace {

using teflow::sparse::VoxelGrid;

int64_t CountParameters(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

TEST(VoxelGrid, PaperGridAndBadOptions) {
  const VoxelGrid g =
      VoxelGrid::FromOptions({0.15, 0.15, 0.15}, {-38.4, -38.4, -3, 38.4, 38.4, 3}, "backbone/x");
  EXPECT_EQ(g.Shape(), (std::vector<int64_t>{512, 512, 40}));
  EXPECT_THROW(VoxelGrid::FromOptions({0.15, 0.15}, {-1, -1, -1, 1, 1, 1}, "b"),
               teflow::ConfigError);
  EXPECT_THROW(VoxelGrid::FromOptions({0.15, 0.15, 0.0}, {-1, -1, -1, 1, 1, 1}, "b"),
               teflow::ConfigError);
  EXPECT_THROW(VoxelGrid::FromOptions({0.3, 0.3, 0.3}, {-1, -1, -1, 1, 1, 1}, "b"),
               teflow::ConfigError);  // 2/0.3
  try {
    VoxelGrid::FromOptions({0.5, 0.5, 0.5}, {1, -1, -1, -1, 1, 1}, "backbone/deltaflow");
    FAIL();
  } catch (const teflow::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("backbone/deltaflow: point_cloud_range x max"),
              std::string::npos)
        << e.what();
  }
}

TEST(PillarFeatureNet, NineDimensionalInputAndVoxelMeans) {
  const VoxelGrid g = VoxelGrid::FromOptions({1, 1, 1}, {0, 0, 0, 4, 4, 2}, "test");
  teflow::sparse::PillarFeatureNet pfn(4, g);
  // Identity-like weights so the 9-d input is readable: feature j = input j for j < 4... use
  // a weight that picks inputs 3, 4, 6, 7 (offsets from the voxel mean x, y and the centre x, y).
  torch::NoGradGuard no_grad;
  pfn->linear->weight.zero_();
  pfn->linear->weight[0][3] = 1;
  pfn->linear->weight[1][4] = 1;
  pfn->linear->weight[2][6] = 1;
  pfn->linear->weight[3][0] = 1;
  pfn->eval();  // running stats 0/1: BN is (x − 0)/sqrt(1 + 1e−3)
  const torch::Tensor points = torch::tensor({0.2f,
                                              0.5f,
                                              0.5f,  // voxel (0,0,0)
                                              0.6f,
                                              0.5f,
                                              0.5f,  // voxel (0,0,0)
                                              2.5f,
                                              3.5f,
                                              1.5f,  // voxel (2,3,1)
                                              9.0f,
                                              0.5f,
                                              0.5f})  // outside the grid
                                   .view({4, 3});
  const auto enc = pfn->forward(points);
  EXPECT_EQ(enc.kept.sizes(), (std::vector<int64_t>{3}));
  EXPECT_EQ(enc.voxel_coords.size(0), 2);
  const double s = 1.0 / std::sqrt(1.0 + 1e-3);
  // Point 0: x − mean_x = 0.2 − 0.4 = −0.2 → ReLU 0; point 1: +0.2. Centre x = 0.5: −0.3 → 0, +0.1.
  EXPECT_NEAR(enc.point_features[0][0].item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(enc.point_features[1][0].item<double>(), 0.2 * s, 1e-6);
  EXPECT_NEAR(enc.point_features[1][2].item<double>(), 0.1 * s, 1e-6);
  EXPECT_NEAR(enc.point_features[2][3].item<double>(), 2.5 * s, 1e-6);
  // Voxel features are the means of their points' features.
  const torch::Tensor mean0 = (enc.point_features[0] + enc.point_features[1]) / 2;
  EXPECT_TRUE(torch::allclose(enc.voxel_features[0], mean0));
  EXPECT_TRUE(torch::allclose(enc.voxel_features[1], enc.point_features[2]));
  EXPECT_EQ(CountParameters(*pfn), 9 * 4 + 2 * 4);
}

// forward_frames (every frame of a batch in one pass) against forward called once per frame in the
// same order, on two encoders with the same weights: kept rows, voxels, point and voxel features,
// the gradients of the linear layer and of the batch norm, and the running statistics (updated
// frame by frame). The frames include an empty one, one of a single point (its batch norm uses the
// running statistics in training), and points outside the grid or not finite.
TEST(PillarFeatureNet, FramesInOnePassEqualOneCallPerFrame) {
  const VoxelGrid g = VoxelGrid::FromOptions({0.5, 0.5, 0.5}, {-8, -8, -2, 8, 8, 2}, "test");
  torch::manual_seed(11);
  std::vector<torch::Tensor> frames;
  for (int f = 0; f < 5; ++f) {
    // Clustered points (several per voxel), a few beyond the grid.
    const torch::Tensor centres = torch::rand({40 + 30 * f, 3}) * 18 - 9;
    frames.push_back((centres.repeat({4, 1}) + torch::randn({4 * centres.size(0), 3}) * 0.2)
                         .to(torch::kFloat32));
  }
  frames[1][3][0] = std::numeric_limits<float>::quiet_NaN();
  frames.insert(frames.begin() + 2, torch::zeros({0, 3}));
  frames.push_back(torch::tensor({{0.1f, 0.2f, 0.3f}}));
  for (bool training : {true, false}) {
    torch::manual_seed(3);
    teflow::sparse::PillarFeatureNet one_pass(8, g);
    torch::manual_seed(3);
    teflow::sparse::PillarFeatureNet per_frame(8, g);
    one_pass->train(training);
    per_frame->train(training);
    const auto batched = one_pass->forward_frames(frames);
    std::vector<teflow::sparse::EncodedFrame> single;
    for (const auto& f : frames) single.push_back(per_frame->forward(f));
    ASSERT_EQ(batched.size(), frames.size());
    torch::Tensor loss_a = torch::zeros({}), loss_b = torch::zeros({});
    torch::manual_seed(4);
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const std::string what = (training ? "train frame " : "eval frame ") + std::to_string(f);
      EXPECT_TRUE(batched[f].kept.equal(single[f].kept)) << what;
      EXPECT_TRUE(batched[f].kept_voxel.equal(single[f].kept_voxel)) << what;
      EXPECT_TRUE(batched[f].voxel_coords.equal(single[f].voxel_coords)) << what;
      EXPECT_TRUE(torch::allclose(batched[f].point_features, single[f].point_features, 1e-5, 1e-6))
          << what;
      EXPECT_TRUE(torch::allclose(batched[f].voxel_features, single[f].voxel_features, 1e-5, 1e-6))
          << what;
      const torch::Tensor wp = torch::randn(single[f].point_features.sizes());
      const torch::Tensor wv = torch::randn(single[f].voxel_features.sizes());
      loss_a =
          loss_a + (batched[f].point_features * wp).sum() + (batched[f].voxel_features * wv).sum();
      loss_b =
          loss_b + (single[f].point_features * wp).sum() + (single[f].voxel_features * wv).sum();
    }
    EXPECT_EQ(batched[2].kept.size(0), 0);
    EXPECT_LT(batched[1].kept.size(0), frames[1].size(0));  // the NaN row and out-of-grid rows
    loss_a.backward();
    loss_b.backward();
    EXPECT_TRUE(torch::allclose(
        one_pass->linear->weight.grad(), per_frame->linear->weight.grad(), 1e-4, 1e-5));
    EXPECT_TRUE(torch::allclose(
        one_pass->norm->bn->weight.grad(), per_frame->norm->bn->weight.grad(), 1e-4, 1e-5));
    EXPECT_TRUE(torch::allclose(
        one_pass->norm->bn->bias.grad(), per_frame->norm->bn->bias.grad(), 1e-4, 1e-5));
    EXPECT_TRUE(torch::allclose(
        one_pass->norm->bn->running_mean, per_frame->norm->bn->running_mean, 1e-5, 1e-7));
    EXPECT_TRUE(torch::allclose(
        one_pass->norm->bn->running_var, per_frame->norm->bn->running_var, 1e-5, 1e-7));
    EXPECT_TRUE(
        one_pass->norm->bn->num_batches_tracked.equal(per_frame->norm->bn->num_batches_tracked));
    if (training) {  // five frames of ≥ 2 points trained, each moving the running mean
      EXPECT_EQ(one_pass->norm->bn->num_batches_tracked.item<int64_t>(), 5);
      EXPECT_GT(one_pass->norm->bn->running_mean.abs().max().item<double>(), 0.0);
    }
  }
}

TEST(PointHead, ParametersAndShape) {
  teflow::sparse::PointHead head(16, 16);
  EXPECT_EQ(CountParameters(*head), 1219);  // reference §7: the DeltaFlow head
  const torch::Tensor out = head->forward(torch::randn({10, 16}), torch::randn({10, 16}));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{10, 3}));
}

TEST(SparseBatchNorm, NormalisesOverRowsAndToleratesOneRow) {
  teflow::sparse::SparseBatchNorm bn(3);
  const torch::Tensor x = torch::randn({50, 3}) * 4 + 2;
  const torch::Tensor y = bn->forward(x);
  EXPECT_LT(y.mean(0).abs().max().item<double>(), 1e-5);
  const torch::Tensor before = bn->bn->running_mean.clone();
  const torch::Tensor one = bn->forward(torch::randn({1, 3}));
  EXPECT_EQ(one.sizes(), (std::vector<int64_t>{1, 3}));
  EXPECT_TRUE(bn->bn->running_mean.equal(before));
  EXPECT_EQ(bn->forward(torch::zeros({0, 3})).size(0), 0);
}

}  // namespace
