// The nearest-neighbour path for GPU tensors (LibTorch operations), run on the CPU against the k-d
// tree: the same neighbours and distances on random and LiDAR-like clouds (ties aside), the bounded
// search's contract, and the truncated chamfer — loss and gradient — through the same call the
// losses make, switched with ScopedSearchPath.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <utility>

#include "teflow/core/error.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/device_nearest.hpp"
#include "teflow/geometry/knn.hpp"

namespace teflow {
namespace {

std::pair<torch::Tensor, torch::Tensor> LidarPair() {
  const auto frames = GenerateSynthScene(SynthPresetNamed("smoke"), 42069, 0, 2);
  return {frames[0].points, frames[1].points};
}

std::pair<torch::Tensor, torch::Tensor> RandomPair() {
  torch::manual_seed(5);
  return {torch::rand({3000, 3}) * 60 - 30, torch::rand({4000, 3}) * 60 - 30};
}

// Same squared distances everywhere; the same index wherever the tree's neighbour is not tied.
void ExpectSameNeighbours(const KnnResult& torch_path,
                          const KnnResult& tree,
                          const std::string& what) {
  ASSERT_EQ(torch_path.index.sizes(), tree.index.sizes()) << what;
  EXPECT_TRUE(torch::allclose(torch_path.dist2, tree.dist2, 1e-5, 1e-5))
      << what << ": max difference " << (torch_path.dist2 - tree.dist2).abs().max().item<double>();
  const torch::Tensor differ = torch_path.index != tree.index;
  const double share = differ.to(torch::kFloat64).mean().item<double>();
  EXPECT_LT(share, 1e-3) << what << ": " << differ.sum().item<int64_t>() << " indices differ";
}

TEST(DeviceNearest, EqualsTheKdTreeOnRandomAndLidarClouds) {
  for (const auto& [name, pair] : {std::make_pair(std::string("random"), RandomPair()),
                                   std::make_pair(std::string("lidar"), LidarPair())}) {
    const auto& [a, b] = pair;
    ExpectSameNeighbours(TorchNearest(a, b, 1), NearestNeighbors(a, b, 1), name + " k=1");
    ExpectSameNeighbours(TorchNearest(b, a, 1), NearestNeighbors(b, a, 1), name + " k=1 reverse");
    ExpectSameNeighbours(TorchNearest(a, b, 4), NearestNeighbors(a, b, 4), name + " k=4");
    // Bounded: beyond 1 m (squared) there is no neighbour, index −1 and +inf, as the tree says.
    const KnnResult within = TorchNearestWithin(a, b, 1.0);
    const KnnResult tree = KdTree(b).NearestWithin(a, 1.0);
    EXPECT_TRUE(torch::equal(within.index < 0, tree.index < 0)) << name;
    const torch::Tensor found = tree.index >= 0;
    EXPECT_TRUE(torch::allclose(
        within.dist2.masked_select(found), tree.dist2.masked_select(found), 1e-5, 1e-5))
        << name;
    EXPECT_GT(found.sum().item<int64_t>(), 0) << name;
    EXPECT_GT((~found).sum().item<int64_t>(), 0) << name;
  }
}

TEST(DeviceNearest, ExactDistancesAndErrors) {
  // One query, hand-computed: (0,0,0) against (3,4,0), (1,0,0), (0,2,0) -> 1, 4, 25.
  const torch::Tensor q = torch::zeros({1, 3});
  const torch::Tensor p = torch::tensor({{3.f, 4.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 2.f, 0.f}});
  const KnnResult r = TorchNearest(q, p, 3);
  EXPECT_TRUE(torch::equal(r.index, torch::tensor({{1, 2, 0}}, torch::kInt64)));
  EXPECT_TRUE(torch::allclose(r.dist2, torch::tensor({{1.f, 4.f, 25.f}})));
  EXPECT_THROW(TorchNearest(q, p, 4), ShapeError);
  EXPECT_THROW(TorchNearest(torch::zeros({2, 2}), p, 1), ShapeError);
  const KnnResult none = TorchNearestWithin(q, torch::zeros({0, 3}), 1.0);
  EXPECT_EQ(none.index.item<int64_t>(), -1);
}

TEST(DeviceNearest, ChamferThroughTheTorchPathEqualsTheTreeWithItsGradient) {
  const auto [a0, b] = LidarPair();
  for (const double truncate : {-1.0, 4.0}) {
    torch::Tensor grads[2];
    double losses[2];
    for (int path = 0; path < 2; ++path) {
      const ScopedSearchPath scope(path == 0 ? SearchPath::kTree : SearchPath::kTorch);
      EXPECT_EQ(UsesTorchSearch(SearchPath::kAuto, a0), path == 1);
      torch::Tensor a = (a0 + 0.3).requires_grad_(true);
      const ChamferTerms c = TruncatedChamfer(a, b, truncate);
      c.loss.backward();
      losses[path] = c.loss.item<double>();
      grads[path] = a.grad().clone();
    }
    EXPECT_NEAR(losses[1], losses[0], 1e-5 * losses[0]) << "truncate " << truncate;
    EXPECT_TRUE(torch::allclose(grads[1], grads[0], 1e-4, 1e-7)) << "truncate " << truncate;
  }
  EXPECT_FALSE(
      UsesTorchSearch(SearchPath::kAuto, a0));  // the scope ended: CPU tensors use the tree
  EXPECT_TRUE(UsesTorchSearch(SearchPath::kTorch, a0));
}

}  // namespace
}  // namespace teflow
