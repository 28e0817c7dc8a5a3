// BallQuery (teflow/geometry/ball_query.hpp): a hand-sized case (first in index order, not
// nearest; strict radius; padding with the first found; -1 for nothing found), random clouds
// against a brute-force scan, and clear errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/geometry/ball_query.hpp"

namespace teflow {
namespace {

// The op's definition, scanned over every point in index order.
torch::Tensor BruteBallQuery(const torch::Tensor& q, const torch::Tensor& p, double r, int64_t k) {
  torch::Tensor out = torch::full({q.size(0), k}, -1, torch::kInt64);
  const auto qa = q.accessor<float, 2>();
  const auto pa = p.accessor<float, 2>();
  const float r2 = static_cast<float>(r * r);
  for (int64_t i = 0; i < q.size(0); ++i) {
    int64_t count = 0;
    for (int64_t j = 0; j < p.size(0) && count < k; ++j) {
      const float dx = pa[j][0] - qa[i][0], dy = pa[j][1] - qa[i][1], dz = pa[j][2] - qa[i][2];
      if (dx * dx + dy * dy + dz * dz < r2) {
        if (count == 0) out[i].fill_(j);
        out[i][count++] = j;
      }
    }
  }
  return out;
}

TEST(BallQuery, FirstInIndexOrderWithinTheStrictRadiusPaddedWithTheFirst) {
  // Query at the origin; points at x = 1.5, 0.1, 2.0 (on the radius: out), 0.5, 9.
  const torch::Tensor p = torch::tensor(
      {{1.5f, 0.f, 0.f}, {0.1f, 0.f, 0.f}, {2.0f, 0.f, 0.f}, {0.5f, 0.f, 0.f}, {9.0f, 0.f, 0.f}});
  const torch::Tensor q = torch::tensor({{0.f, 0.f, 0.f}, {50.f, 0.f, 0.f}});
  const torch::Tensor idx = BallQuery(q, p, 2.0, 2);
  // The first two within 2 m in index order are rows 0 and 1, though row 3 is nearer than row 0.
  EXPECT_TRUE(idx[0].equal(torch::tensor({0, 1}, torch::kInt64))) << idx;
  EXPECT_TRUE(idx[1].equal(torch::tensor({-1, -1}, torch::kInt64))) << idx;
  const torch::Tensor padded = BallQuery(q.slice(0, 0, 1), p, 2.0, 5);
  EXPECT_TRUE(padded[0].equal(torch::tensor({0, 1, 3, 0, 0}, torch::kInt64))) << padded;
}

TEST(BallQuery, RandomCloudsEqualABruteForceScan) {
  torch::manual_seed(3);
  for (const auto& [n, k, r] : std::vector<std::tuple<int64_t, int64_t, double>>{
           {300, 8, 1.0}, {800, 64, 2.0}, {500, 3, 0.4}}) {
    const torch::Tensor p = torch::rand({n, 3}) * torch::tensor({12.f, 12.f, 2.f}) - 6;
    const torch::Tensor q = torch::cat({p.slice(0, 0, 100), torch::rand({50, 3}) * 14 - 7});
    EXPECT_TRUE(BallQuery(q, p, r, k, 2).equal(BruteBallQuery(q, p, r, k)))
        << "n " << n << " k " << k << " r " << r;
  }
}

TEST(BallQuery, ClearErrors) {
  const torch::Tensor p = torch::zeros({4, 3});
  EXPECT_THROW(BallQuery(torch::zeros({4, 2}), p, 1.0, 2), ShapeError);
  EXPECT_THROW(BallQuery(p, p, 0.0, 2), ShapeError);
  EXPECT_THROW(BallQuery(p, p, 1.0, 0), ShapeError);
  EXPECT_EQ(BallQuery(torch::zeros({0, 3}), p, 1.0, 2).sizes(), (std::vector<int64_t>{0, 2}));
}

}  // namespace
}  // namespace teflow
