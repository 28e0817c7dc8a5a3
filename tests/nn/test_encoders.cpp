// The shared network pieces: the voxel grid, the pillar feature encoder (9-d input by hand, voxel
// means of point features, dropped out-of-grid points), the point head and the batch norm over
// active sites.
#include <gtest/gtest.h>
#include <torch/torch.h>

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
