// k-NN (FLANN) against brute force; truncated chamfer by hand, against brute force, and its
// gradient against finite differences.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/core/error.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/testing/finite_difference.hpp"

namespace teflow {
namespace {

torch::Tensor Cloud(int64_t n, int seed) {
  torch::manual_seed(seed);
  return torch::rand({n, 3}) * torch::tensor({40.f, 40.f, 4.f}) - torch::tensor({20.f, 20.f, 2.f});
}

TEST(Knn, KdTreeEqualsBruteForce) {
  const torch::Tensor points = Cloud(3000, 1), queries = Cloud(2000, 2);
  for (int k : {1, 4}) {
    const KnnResult tree = NearestNeighbors(queries, points, k, 2);
    const KnnResult brute = BruteForceNearest(queries, points, k);
    EXPECT_TRUE(torch::allclose(tree.dist2, brute.dist2, 1e-5, 1e-5)) << "k = " << k;
    EXPECT_TRUE(torch::equal(tree.index, brute.index)) << "k = " << k;
  }
  // Thread count does not change the result.
  const KdTree tree(points);
  EXPECT_TRUE(torch::equal(tree.Query(queries, 1, 1).index, tree.Query(queries, 1, 2).index));
}

TEST(Knn, HandExampleTiesAndErrors) {
  const torch::Tensor points = torch::tensor({{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 2.f, 0.f}});
  const KnnResult r = BruteForceNearest(torch::tensor({{0.5f, 0.f, 0.f}, {0.f, 1.9f, 0.f}}), points, 2);
  EXPECT_EQ(r.index[0][0].item<int64_t>(), 0);  // tie between rows 0 and 1: the lower index
  EXPECT_FLOAT_EQ(r.dist2[0][0].item<float>(), 0.25f);
  EXPECT_EQ(r.index[1][0].item<int64_t>(), 2);
  EXPECT_NEAR(r.dist2[1][0].item<float>(), 0.01f, 1e-6);
  EXPECT_THROW(NearestNeighbors(torch::zeros({2, 2}), points), ShapeError);
  EXPECT_THROW(NearestNeighbors(torch::zeros({2, 3}), points, 4), ShapeError);
  EXPECT_EQ(NearestNeighbors(torch::zeros({0, 3}), points).index.size(0), 0);
}

TEST(Chamfer, HandComputedTruncation) {
  // a0 -> b0 at 0.1 m (d² 0.01), a1 -> b0 at 3 m (d² 9, beyond τ = 4).
  const torch::Tensor a = torch::tensor({{0.f, 0.f, 0.f}, {3.1f, 0.f, 0.f}});
  const torch::Tensor b = torch::tensor({{0.1f, 0.f, 0.f}});
  const ChamferTerms t = TruncatedChamfer(a, b, 4.0);
  EXPECT_NEAR(t.dist0[1].item<double>(), 9.0, 1e-5);
  // direction a->b keeps only a0 (0.01); direction b->a: b0's nearest is a0 (0.01).
  EXPECT_NEAR(t.loss.item<double>(), 0.01 + 0.01, 1e-6);
  EXPECT_NEAR(TruncatedChamfer(a, b).loss.item<double>(), (0.01 + 9.0) / 2 + 0.01, 1e-5);
  // Nothing within τ in one direction: NaN, as the reference (the trainer skips the term).
  EXPECT_TRUE(std::isnan(TruncatedChamfer(a, b + 10, 4.0).loss.item<double>()));
  EXPECT_THROW(TruncatedChamfer(torch::zeros({0, 3}), b), ShapeError);
}

TEST(Chamfer, EqualsBruteForceOnRandomClouds) {
  const torch::Tensor a = Cloud(1500, 3), b = Cloud(1200, 4);
  const double tau = 0.5;
  const torch::Tensor d0 = std::get<0>(torch::cdist(a.to(torch::kFloat64), b.to(torch::kFloat64)).pow(2).min(1));
  const torch::Tensor d1 = std::get<0>(torch::cdist(b.to(torch::kFloat64), a.to(torch::kFloat64)).pow(2).min(1));
  const double expected = d0.index({d0 <= tau}).mean().item<double>() + d1.index({d1 <= tau}).mean().item<double>();
  EXPECT_NEAR(TruncatedChamfer(a, b, tau).loss.item<double>(), expected, 1e-5);
  const double plain = d0.mean().item<double>() + d1.mean().item<double>();
  EXPECT_NEAR(TruncatedChamfer(a, b).loss.item<double>(), plain, 1e-4);
}

TEST(Chamfer, GradientMatchesFiniteDifferences) {
  const torch::Tensor a = Cloud(40, 5).to(torch::kFloat64) * 0.1, b = Cloud(30, 6).to(torch::kFloat64) * 0.1;
  auto wrt_a = [&](const torch::Tensor& x) { return TruncatedChamfer(x, b, 0.5).loss; };
  auto wrt_b = [&](const torch::Tensor& x) { return TruncatedChamfer(a, x, 0.5).loss; };
  EXPECT_LT(teflow::testing::MaxGradientError(wrt_a, a), 1e-6);
  EXPECT_LT(teflow::testing::MaxGradientError(wrt_b, b), 1e-6);
}

}  // namespace
}  // namespace teflow
