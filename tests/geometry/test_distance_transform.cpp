// The exact Euclidean distance transform against brute force, and FastNSF's grid lookup against
// hand-computed values (teflow/geometry/distance_transform.hpp).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/geometry/distance_transform.hpp"

namespace {

TEST(DistanceTransform, ExactTransformEqualsBruteForceOnRandomGrids) {
  torch::manual_seed(11);
  for (const auto& dims : std::vector<std::vector<int64_t>>{{9, 7, 5}, {1, 12, 3}, {16, 16, 16}}) {
    for (double density : {0.002, 0.05, 0.5}) {
      torch::Tensor occupied = torch::rand(dims) < density;
      occupied.view({-1})[0] = true;  // at least one occupied cell
      const torch::Tensor exact = teflow::ExactDistanceTransform(occupied, 0.1);
      const torch::Tensor brute = teflow::BruteForceDistanceTransform(occupied, 0.1);
      EXPECT_LT((exact - brute).abs().max().item<float>(), 1e-5f)
          << c10::str(dims) << " density " << density;
    }
  }
}

TEST(DistanceTransform, SingleCellGivesTheDistanceToItAndEmptyGivesInfinity) {
  torch::Tensor occupied = torch::zeros({5, 5, 5}, torch::kBool);
  occupied[1][2][3] = true;
  const torch::Tensor d = teflow::ExactDistanceTransform(occupied, 0.5);
  EXPECT_FLOAT_EQ(d[1][2][3].item<float>(), 0.0f);
  EXPECT_FLOAT_EQ(d[4][2][3].item<float>(), 1.5f);                       // 3 cells along x
  EXPECT_NEAR(d[4][4][4].item<float>(), 0.5f * std::sqrt(14.0f), 1e-6);  // (3, 2, 1) cells
  const torch::Tensor none =
      teflow::ExactDistanceTransform(torch::zeros({3, 2, 2}, torch::kBool), 0.1);
  EXPECT_TRUE(torch::isinf(none).all().item<bool>());
  EXPECT_THROW(teflow::ExactDistanceTransform(torch::zeros({3, 3}, torch::kBool), 0.1),
               teflow::ShapeError);
}

TEST(DistanceTransform, GridLookupInterpolatesTrilinearlyAndPassesGradients) {
  // One point at the origin, cells every 0.1 m from (-1, -1, -1): the point occupies cell (10, 10,
  // 10).
  const teflow::DistanceGrid grid =
      teflow::DistanceGrid::Build(torch::zeros({1, 3}), {-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}, 10.0);
  ASSERT_EQ(grid.distance.sizes(), (std::vector<int64_t>{22, 22, 22}));
  torch::Tensor q =
      torch::tensor(
          {{0.0f, 0.0f, 0.0f}, {0.3f, 0.0f, 0.0f}, {0.05f, 0.0f, 0.0f}, {5.0f, 0.0f, 0.0f}})
          .requires_grad_(true);
  const torch::Tensor d = grid.Lookup(q);
  EXPECT_NEAR(d[0].item<float>(), 0.0f, 1e-6);
  EXPECT_NEAR(d[1].item<float>(), 0.3f, 1e-5);
  EXPECT_NEAR(d[2].item<float>(), 0.05f, 1e-5);  // halfway between cells at 0 and 0.1 m
  EXPECT_NEAR(d[3].item<float>(), 1.1f, 1e-5);   // clipped to the last cell, x = 1.1 m
  d.sum().backward();
  EXPECT_NEAR(q.grad()[1][0].item<float>(), 1.0f, 1e-3);  // ∂d/∂x = 1 along the x axis
  EXPECT_NEAR(q.grad()[3][0].item<float>(), 0.0f, 1e-6);  // clipped: no gradient
}

}  // namespace
