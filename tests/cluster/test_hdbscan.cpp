// HDBSCAN: core distances and the MST against brute force, the reference's labels on a tie-free
// set, the selection rules on hand-built layouts, and the edge cases (empty, too few points,
// duplicates); the adjusted Rand index by hand.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include "teflow/cluster/agreement.hpp"
#include "teflow/cluster/hdbscan.hpp"
#include "teflow/core/error.hpp"

namespace teflow {
namespace {

torch::Tensor ReadFixture(const std::string& name, torch::ScalarType dtype, int64_t columns) {
  std::ifstream in(std::string(TEFLOW_SOURCE_DIR) + "/tests/cluster/fixtures/" + name,
                   std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const int64_t item = dtype == torch::kFloat64 ? 8 : 4;
  const auto rows = static_cast<int64_t>(bytes.size()) / (item * columns);
  return torch::from_blob(bytes.data(), {rows, columns}, dtype).clone().squeeze(1);
}

// Blob of n points around centre (normal, σ) from a fixed generator.
torch::Tensor Blob(int64_t n, std::vector<double> centre, double sigma, int seed) {
  torch::manual_seed(seed);
  return torch::randn({n, 3}, torch::kFloat64) * sigma + torch::tensor(centre, torch::kFloat64);
}

TEST(Hdbscan, CoreDistancesAndMstEqualBruteForce) {
  const torch::Tensor p = torch::cat({Blob(400, {0, 0, 0}, 1.0, 1),
                                      Blob(300, {6, 1, 0}, 0.7, 2),
                                      torch::rand({100, 3}, torch::kFloat64) * 20 - 10});
  HdbscanOptions options;
  options.min_samples(5).alpha(1.2).min_cluster_size(10);
  const HdbscanResult r = Hdbscan(p, options);
  // Core distance: the 5th nearest OTHER point.
  const torch::Tensor d = torch::cdist(p, p);
  const torch::Tensor core = std::get<0>(d.sort(1)).select(1, 5);
  EXPECT_TRUE(torch::allclose(r.core_distance, core, 0, 1e-12));
  // The MST's total weight equals Prim's on the dense mutual-reachability matrix.
  const torch::Tensor mrd = torch::max(torch::max(core.unsqueeze(0), core.unsqueeze(1)), d / 1.2);
  const int64_t n = p.size(0);
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  std::vector<char> in_tree(n, 0);
  auto m = mrd.accessor<double, 2>();
  double total = 0;
  int64_t current = 0;
  in_tree[0] = 1;
  for (int64_t step = 1; step < n; ++step) {
    int64_t next = -1;
    for (int64_t j = 0; j < n; ++j) {
      if (in_tree[j]) continue;
      best[j] = std::min(best[j], m[current][j]);
      if (next < 0 || best[j] < best[next]) next = j;
    }
    total += best[next];
    in_tree[next] = 1;
    current = next;
  }
  ASSERT_EQ(r.mst.size(0), n - 1);
  EXPECT_NEAR(r.mst.select(1, 2).sum().item<double>(), total, 1e-9);
  // Ascending weights, and every edge's weight is the mrd of its endpoints.
  const torch::Tensor w = r.mst.select(1, 2);
  EXPECT_TRUE((w.slice(0, 1) >= w.slice(0, 0, n - 2)).all().item<bool>());
  const torch::Tensor a = r.mst.select(1, 0).to(torch::kInt64),
                      b = r.mst.select(1, 1).to(torch::kInt64);
  EXPECT_TRUE(torch::allclose(w, mrd.index({a, b}), 0, 1e-12));
}

TEST(Hdbscan, ReproducesTheReferenceLabelsOnATieFreeSet) {
  const torch::Tensor points = ReadFixture("blobs_points_f64.bin", torch::kFloat64, 3);
  const torch::Tensor reference =
      ReadFixture("blobs_labels_reference_i32.bin", torch::kInt32, 1).to(torch::kInt64);
  ASSERT_EQ(points.size(0), 260);
  ASSERT_EQ(reference.size(0), 260);
  HdbscanOptions options;  // min_cluster_size 20, ε 0, alpha 1
  const HdbscanResult r = Hdbscan(points, options);
  EXPECT_EQ(r.clusters, 3);
  EXPECT_TRUE(torch::equal(r.labels, reference))
      << "labels and their numbering match the reference";
  EXPECT_EQ(AdjustedRandIndex(r.labels, reference), 1.0);
  // float32 input and one thread give the same answer.
  options.threads(1);
  EXPECT_TRUE(torch::equal(Hdbscan(points.to(torch::kFloat32).to(torch::kFloat64), options).labels,
                           reference));
}

TEST(Hdbscan, EpsilonKeepsClustersCloserThanEpsilonTogether) {
  // A and B are 1.0 m apart and tight; C is 30 m away. Plain EOM finds three clusters; with
  // ε = 1.5 m A and B (born at about 1 m) are replaced by their parent (born at about 30 m).
  const torch::Tensor p = torch::cat({Blob(40, {0, 0, 0}, 0.05, 3),
                                      Blob(40, {1.0, 0, 0}, 0.05, 4),
                                      Blob(40, {30, 0, 0}, 0.05, 5)});
  HdbscanOptions options;
  const HdbscanResult plain = Hdbscan(p, options);
  EXPECT_EQ(plain.clusters, 3);
  options.cluster_selection_epsilon(1.5);
  const HdbscanResult merged = Hdbscan(p, options);
  ASSERT_EQ(merged.clusters, 2);
  EXPECT_TRUE((merged.labels.slice(0, 0, 80) == merged.labels[0]).all().item<bool>());
  EXPECT_NE(merged.labels[0].item<int64_t>(), merged.labels[100].item<int64_t>());
  // ε never merges across the root: with C removed, A and B stay two clusters.
  EXPECT_EQ(Hdbscan(p.slice(0, 0, 80), options).clusters, 2);
}

TEST(Hdbscan, EdgeCases) {
  HdbscanOptions options;
  // No points, one point, fewer than min_cluster_size: all noise, no cluster.
  EXPECT_EQ(Hdbscan(torch::zeros({0, 3}), options).labels.size(0), 0);
  EXPECT_EQ(Hdbscan(torch::zeros({1, 3}), options).labels[0].item<int64_t>(), -1);
  const HdbscanResult few = Hdbscan(Blob(19, {0, 0, 0}, 0.1, 6), options);
  EXPECT_EQ(few.clusters, 0);
  EXPECT_TRUE((few.labels == -1).all().item<bool>());
  // Duplicate points (zero distances, infinite λ): two stacks of 50 identical points.
  const torch::Tensor dup = torch::cat(
      {torch::zeros({50, 3}, torch::kFloat64), torch::full({50, 3}, 10.0, torch::kFloat64)});
  const HdbscanResult d = Hdbscan(dup, options);
  EXPECT_EQ(d.clusters, 2);
  EXPECT_TRUE((d.labels.slice(0, 0, 50) == d.labels[0]).all().item<bool>());
  EXPECT_TRUE((d.labels.slice(0, 50) == d.labels[50]).all().item<bool>());
  EXPECT_NE(d.labels[0].item<int64_t>(), d.labels[50].item<int64_t>());
  // One blob alone is not a cluster (the root is never selected), as in the reference.
  EXPECT_EQ(Hdbscan(Blob(100, {0, 0, 0}, 0.3, 7), options).clusters, 0);
  // Bad input names the problem.
  torch::Tensor bad = Blob(30, {0, 0, 0}, 1.0, 8);
  bad[4][1] = std::nan("");
  EXPECT_THROW(Hdbscan(bad, options), ShapeError);
  EXPECT_THROW(Hdbscan(torch::zeros({5, 2}), options), ShapeError);
}

TEST(AdjustedRandIndex, HandValues) {
  const torch::Tensor a = torch::tensor({0, 0, 1, 1});
  EXPECT_DOUBLE_EQ(AdjustedRandIndex(a, torch::tensor({5, 5, -1, -1})), 1.0);  // renaming only
  // sklearn.metrics.adjusted_rand_score([0, 0, 1, 1], [0, 0, 1, 2]) = 0.5714285714...
  EXPECT_NEAR(AdjustedRandIndex(a, torch::tensor({0, 0, 1, 2})), 4.0 / 7.0, 1e-12);
  // adjusted_rand_score([0, 0, 1, 1], [0, 1, 0, 1]) = -0.5
  EXPECT_NEAR(AdjustedRandIndex(a, torch::tensor({0, 1, 0, 1})), -0.5, 1e-12);
  EXPECT_DOUBLE_EQ(AdjustedRandIndex(torch::tensor({3, 3, 3}), torch::tensor({1, 1, 1})), 1.0);
  EXPECT_THROW(AdjustedRandIndex(a, torch::tensor({0, 1})), ShapeError);
}

}  // namespace
}  // namespace teflow
