// k-NN (both back ends) against brute force; truncated chamfer by hand, against brute force, and
// its gradient against finite differences.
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

TEST(Knn, BothBackEndsEqualBruteForce) {
  // 6000 queries take the Morton-ordered, multi-block path; 300 the direct one.
  const torch::Tensor points = Cloud(3000, 1);
  for (int64_t nq : {300, 6000}) {
    const torch::Tensor queries = Cloud(nq, 2);
    const KnnResult brute17 = BruteForceNearest(queries, points, 17);
    for (KnnBackend backend : {KnnBackend::kCompact, KnnBackend::kFlann}) {
      for (int k : {1, 4, 17}) {
        const KnnResult tree = NearestNeighbors(queries, points, k, 2, backend);
        const KnnResult brute{brute17.dist2.slice(1, 0, k), brute17.index.slice(1, 0, k)};
        const std::string what = "k = " + std::to_string(k) + ", backend " +
                                 (backend == KnnBackend::kCompact ? "compact" : "flann") +
                                 ", n = " + std::to_string(nq);
        EXPECT_TRUE(torch::allclose(tree.dist2, brute.dist2, 1e-5, 1e-5)) << what;
        EXPECT_TRUE(torch::equal(tree.index, brute.index)) << what;
      }
    }
  }
}

TEST(Knn, BoundedSearchEqualsBruteForceWithinTheBound) {
  const torch::Tensor points = Cloud(3000, 1), queries = Cloud(5000, 2);
  const KnnResult brute = BruteForceNearest(queries, points, 1);
  const double bound = 0.5;  // part of the queries have a neighbour this close, part do not
  const torch::Tensor within = brute.dist2.squeeze(1) <= bound;
  ASSERT_GT(within.sum().item<int64_t>(), 1000);
  ASSERT_GT((~within).sum().item<int64_t>(), 1000);
  for (KnnBackend backend : {KnnBackend::kCompact, KnnBackend::kFlann}) {
    const KnnResult r = KdTree(points, backend).NearestWithin(queries, bound, 2);
    EXPECT_TRUE(torch::equal(
        r.index.squeeze(1),
        torch::where(within, brute.index.squeeze(1), torch::full({}, -1, torch::kInt64))));
    EXPECT_TRUE(torch::isinf(r.dist2.squeeze(1).index({~within})).all().item<bool>());
    EXPECT_TRUE(torch::allclose(
        r.dist2.squeeze(1).index({within}), brute.dist2.squeeze(1).index({within}), 1e-5, 1e-5));
  }
  // A neighbour at exactly the bound is found; an empty tree finds nothing.
  const torch::Tensor one = torch::tensor({{1.f, 0.f, 0.f}});
  EXPECT_EQ(KdTree(one).NearestWithin(torch::zeros({1, 3}), 1.0).index.item<int64_t>(), 0);
  EXPECT_EQ(KdTree(one).NearestWithin(torch::zeros({1, 3}), 0.99).index.item<int64_t>(), -1);
  EXPECT_EQ(KdTree(torch::zeros({0, 3}))
                .NearestWithin(torch::zeros({2, 3}), 1.0)
                .index.sum()
                .item<int64_t>(),
            -2);
}

TEST(Knn, LidarLikeCloudWithDuplicatesAndThreads) {
  // Rings of a spinning sensor (dense near, sparse far) plus exact duplicate points: the compact
  // tree must return the lower index among duplicates, like the brute force.
  torch::manual_seed(3);
  const torch::Tensor az = torch::rand({2500}) * 6.2832f,
                      r = torch::rand({2500}).pow(2) * 60.0f + 2.0f;
  torch::Tensor points = torch::stack({r * az.cos(), r * az.sin(), torch::randn({2500}) * 0.3f}, 1);
  points = torch::cat({points, points.slice(0, 0, 500)});
  const torch::Tensor queries =
      torch::cat({points, points}).slice(0, 0, 4500) + torch::randn({4500, 3}) * 0.05f;
  const KnnResult brute = BruteForceNearest(queries, points, 2);
  const KdTree tree(points, KnnBackend::kCompact, 0, 2);
  const KnnResult one = tree.Query(queries, 2, 1), two = tree.Query(queries, 2, 2);
  EXPECT_TRUE(torch::equal(one.index, brute.index));
  EXPECT_TRUE(torch::equal(two.index, one.index));  // thread count does not change the result
  EXPECT_TRUE(torch::allclose(two.dist2, brute.dist2, 1e-5, 1e-4));
  // Querying the points themselves: distance 0, the lower of two duplicate rows.
  const KnnResult self = tree.Query(points.slice(0, 2500, 3000), 1, 2);
  EXPECT_TRUE(torch::equal(self.index.squeeze(1), torch::arange(500)));
  EXPECT_EQ(self.dist2.max().item<float>(), 0.0f);
  // Single-point and leaf-sized trees.
  EXPECT_EQ(KdTree(points.slice(0, 7, 8)).Query(queries, 1).index.max().item<int64_t>(), 0);
  EXPECT_EQ(KdTree(points).backend(), KnnBackend::kCompact);
}

TEST(Knn, QueriesInAnotherTreesLeafOrderGiveTheSameResults) {
  // The chamfer searches each cloud in the other's tree in its own tree's leaf order: a
  // permutation of the rows, spatially coherent, and the same answers as the Morton order.
  const torch::Tensor points = Cloud(3000, 1), queries = Cloud(5000, 2);
  const KdTree tree(points), own(queries);
  const torch::Tensor order = own.LeafOrder();
  ASSERT_EQ(order.size(0), 5000);
  EXPECT_TRUE(torch::equal(std::get<0>(order.sort()), torch::arange(5000)));  // a permutation
  EXPECT_FALSE(torch::equal(order, torch::arange(5000)));
  const KnnResult plain = tree.NearestWithin(queries, 0.5, 2),
                  ordered = tree.NearestWithin(queries, 0.5, 2, order);
  EXPECT_TRUE(torch::equal(plain.index, ordered.index));
  EXPECT_TRUE(torch::equal(plain.dist2, ordered.dist2));
  EXPECT_TRUE(
      torch::equal(tree.Query(queries, 3, 2).index, tree.Query(queries, 3, 2, order).index));
  EXPECT_THROW(tree.NearestWithin(queries, 0.5, 2, order.slice(0, 1)), ShapeError);
  EXPECT_THROW(tree.NearestWithin(queries, 0.5, 2, order.to(torch::kInt32)), ShapeError);
  EXPECT_FALSE(KdTree(points, KnnBackend::kFlann).LeafOrder().defined());
}

TEST(Knn, HandExampleTiesAndErrors) {
  const torch::Tensor points = torch::tensor({{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 2.f, 0.f}});
  const KnnResult r =
      BruteForceNearest(torch::tensor({{0.5f, 0.f, 0.f}, {0.f, 1.9f, 0.f}}), points, 2);
  EXPECT_EQ(r.index[0][0].item<int64_t>(), 0);  // tie between rows 0 and 1: the lower index
  EXPECT_FLOAT_EQ(r.dist2[0][0].item<float>(), 0.25f);
  EXPECT_EQ(r.index[1][0].item<int64_t>(), 2);
  EXPECT_NEAR(r.dist2[1][0].item<float>(), 0.01f, 1e-6);
  EXPECT_THROW(NearestNeighbors(torch::zeros({2, 2}), points), ShapeError);
  EXPECT_THROW(NearestNeighbors(torch::zeros({2, 3}), points, 4), ShapeError);
  EXPECT_EQ(NearestNeighbors(torch::zeros({0, 3}), points).index.size(0), 0);
  const torch::Tensor many = Cloud(100, 4);
  EXPECT_THROW(NearestNeighbors(many, many, 65), ShapeError);  // compact tree: k <= 64
  EXPECT_EQ(NearestNeighbors(many, many, 65, 1, KnnBackend::kFlann).index.size(1), 65);
}

TEST(Chamfer, HandComputedTruncation) {
  // a0 -> b0 at 0.1 m (d² 0.01), a1 -> b0 at 3 m (d² 9, beyond τ = 4).
  const torch::Tensor a = torch::tensor({{0.f, 0.f, 0.f}, {3.1f, 0.f, 0.f}});
  const torch::Tensor b = torch::tensor({{0.1f, 0.f, 0.f}});
  const ChamferTerms t = TruncatedChamfer(a, b, 4.0);
  EXPECT_TRUE(std::isinf(t.dist0[1].item<double>()));  // beyond τ: not searched
  EXPECT_EQ(t.index0[1].item<int64_t>(), -1);
  EXPECT_NEAR(TruncatedChamfer(a, b).dist0[1].item<double>(), 9.0, 1e-5);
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
  const torch::Tensor d0 =
      std::get<0>(torch::cdist(a.to(torch::kFloat64), b.to(torch::kFloat64)).pow(2).min(1));
  const torch::Tensor d1 =
      std::get<0>(torch::cdist(b.to(torch::kFloat64), a.to(torch::kFloat64)).pow(2).min(1));
  const double expected =
      d0.index({d0 <= tau}).mean().item<double>() + d1.index({d1 <= tau}).mean().item<double>();
  EXPECT_NEAR(TruncatedChamfer(a, b, tau).loss.item<double>(), expected, 1e-5);
  const double plain = d0.mean().item<double>() + d1.mean().item<double>();
  EXPECT_NEAR(TruncatedChamfer(a, b).loss.item<double>(), plain, 1e-4);
}

TEST(Chamfer, GradientMatchesFiniteDifferences) {
  const torch::Tensor a = Cloud(40, 5).to(torch::kFloat64) * 0.1,
                      b = Cloud(30, 6).to(torch::kFloat64) * 0.1;
  auto wrt_a = [&](const torch::Tensor& x) { return TruncatedChamfer(x, b, 0.5).loss; };
  auto wrt_b = [&](const torch::Tensor& x) { return TruncatedChamfer(a, x, 0.5).loss; };
  EXPECT_LT(teflow::testing::MaxGradientError(wrt_a, a), 1e-6);
  EXPECT_LT(teflow::testing::MaxGradientError(wrt_b, b), 1e-6);
}

}  // namespace
}  // namespace teflow
