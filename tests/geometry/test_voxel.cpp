// Voxel hashing against an independent computation (torch::unique over floor-divided points) and
// hand-worked cases: negative coordinates, the grid cut, non-finite points, 4-D keys, ranges.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/core/error.hpp"
#include "teflow/geometry/voxel.hpp"

namespace teflow {
namespace {

TEST(Voxel, HandExampleWithNegativeCoordinatesAndGrid) {
  const torch::Tensor p =
      torch::tensor({{0.05, 0.05, 0.05}, {-0.05, 0.0, 0.0}, {0.09, 0.01, 0.02}, {0.25, 0.0, 0.0}},
                    torch::kFloat64);
  const Voxelization v = Voxelize(p, {0.1, 0.1, 0.1});
  ASSERT_EQ(v.coords.size(0), 3);
  EXPECT_TRUE(
      torch::equal(v.coords, torch::tensor({{0, 0, 0}, {-1, 0, 0}, {2, 0, 0}}, torch::kInt32)));
  EXPECT_TRUE(torch::equal(v.point_voxel, torch::tensor({0, 1, 0, 2}, torch::kInt64)));
  EXPECT_TRUE(torch::equal(v.counts, torch::tensor({2, 1, 1}, torch::kInt64)));
  // Grid [0, 2) per axis from origin 0: the voxel at -1 and the one at 2 are dropped.
  const Voxelization g = Voxelize(p, {0.1, 0.1, 0.1}, {0, 0, 0}, std::array<int64_t, 3>{2, 2, 2});
  EXPECT_EQ(g.coords.size(0), 1);
  EXPECT_TRUE(torch::equal(g.point_voxel, torch::tensor({0, -1, 0, -1}, torch::kInt64)));
  // Origin shifts the cells; anisotropic sizes; a NaN point is dropped.
  const torch::Tensor q = torch::tensor({{1.0f, 1.0f, NAN}, {1.0f, 1.0f, 1.0f}});
  const Voxelization o = Voxelize(q, {0.5, 0.25, 2.0}, {-1.0, 0.0, 0.0});
  EXPECT_TRUE(torch::equal(o.point_voxel, torch::tensor({-1, 0}, torch::kInt64)));
  EXPECT_TRUE(torch::equal(o.coords, torch::tensor({{4, 4, 0}}, torch::kInt32)));
  EXPECT_THROW(Voxelize(q, {0.0, 1.0, 1.0}), ShapeError);
  EXPECT_THROW(Voxelize(torch::zeros({2, 2}), {1.0, 1.0, 1.0}), ShapeError);
}

TEST(Voxel, EqualsTorchUniqueOnRandomPoints) {
  torch::manual_seed(5);
  const torch::Tensor p = torch::randn({20000, 3}) * 10.0;
  const Voxelization v = Voxelize(p, {0.3, 0.3, 0.2}, {-1.0, 2.0, 0.5});
  const torch::Tensor expected_coords =
      torch::floor((p.to(torch::kFloat64) - torch::tensor({-1.0, 2.0, 0.5}, torch::kFloat64)) /
                   torch::tensor({0.3, 0.3, 0.2}, torch::kFloat64))
          .to(torch::kInt32);
  // Every point's voxel has its floor-divided coordinates.
  EXPECT_TRUE(torch::equal(v.coords.index_select(0, v.point_voxel), expected_coords));
  // The voxels are exactly the distinct coordinates, and the counts add up.
  const auto unique =
      torch::unique_dim(expected_coords, 0, /*sorted=*/true, /*return_inverse=*/false, true);
  EXPECT_EQ(v.coords.size(0), std::get<0>(unique).size(0));
  EXPECT_EQ(v.counts.sum().item<int64_t>(), 20000);
  const torch::Tensor sorted_counts = std::get<0>(v.counts.sort());
  EXPECT_TRUE(torch::equal(sorted_counts, std::get<0>(std::get<2>(unique).sort())));
}

TEST(Voxel, IndexLookupIn3DAnd4D) {
  const torch::Tensor coords =
      torch::tensor({{0, 0, 0, 0}, {0, -5, 7, 1}, {1, -5, 7, 1}, {0, 131071, -131072, 3}});
  const VoxelIndex index(coords);
  EXPECT_EQ(index.size(), 4);
  const torch::Tensor found = index.Lookup(
      torch::tensor({{1, -5, 7, 1}, {0, 131071, -131072, 3}, {2, -5, 7, 1}, {0, 0, 0, 0}}));
  EXPECT_TRUE(torch::equal(found, torch::tensor({2, 3, -1, 0}, torch::kInt64)));
  // Duplicates keep the first row; growth past the initial capacity keeps every row findable.
  VoxelIndex three(torch::tensor({{1, 2, 3}, {1, 2, 3}}, torch::kInt32));
  EXPECT_EQ(three.size(), 1);
  const torch::Tensor many = torch::stack(
      {torch::arange(1000), torch::arange(1000) * -3, torch::zeros({1000}, torch::kInt64)}, 1);
  const torch::Tensor keys = VoxelIndex::Pack(many);
  for (int64_t i = 0; i < 1000; ++i) three.Insert(keys[i].item<int64_t>(), i + 10);
  EXPECT_EQ(three.size(), 1001);
  EXPECT_EQ(three.Find(keys[777].item<int64_t>()), 787);
  EXPECT_EQ(three.Lookup(torch::tensor({{1, 2, 3}}))[0].item<int64_t>(), 0);
  // Out-of-range keys and mixed dimensions name the problem.
  EXPECT_THROW(VoxelIndex(torch::tensor({{2000, 0, 0, 0}})), ShapeError);
  EXPECT_THROW(VoxelIndex(torch::tensor({{0, 1 << 21, 0}})), ShapeError);
  EXPECT_THROW(index.Lookup(torch::tensor({{1, 2, 3}})), ShapeError);
  EXPECT_THROW(VoxelIndex(torch::zeros({2, 3})), ShapeError);  // float coordinates
}

}  // namespace
}  // namespace teflow
