// TeFlow's temporal ensembling on a hand-computed pool: every switch changes the target exactly as
// the paper's equations predict; small clusters, absent frames, all-zero candidates; the gradient
// through the internal candidate against finite differences.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/losses/temporal_ensembling.hpp"
#include "teflow/testing/finite_difference.hpp"

namespace teflow {
namespace {

// Three points predicted at (1, 0, 0). Frame t+1 displacements (1,0,0), (0.8,0,0), (0,1.2,0);
// frame t−1 displacements (−1,0,0), (−1.1,0,0), (0,0,0). With K = 2 the pool is
//   [(0,1.2,0) t+1, (1,0,0) t+1, (1.1,0,0) t−1, (1,0,0) t−1, internal (1,0,0)]
// paper weights (γ 0.9): 2.196, 1.8, 1.989, 1.8, 2; the x-direction group scores 7.589.
torch::Tensor Predicted() {
  return torch::tensor({{1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, torch::kFloat64);
}
std::vector<FrameEvidence> Evidence() {
  return {
      {+1, torch::tensor({{1.0, 0.0, 0.0}, {0.8, 0.0, 0.0}, {0.0, 1.2, 0.0}}, torch::kFloat64)},
      {-1, torch::tensor({{-1.0, 0.0, 0.0}, {-1.1, 0.0, 0.0}, {0.0, 0.0, 0.0}}, torch::kFloat64)}};
}
EnsembleOptions K2() { return EnsembleOptions().top_k(2); }

void ExpectTarget(const ClusterTarget& t, double x, double y, const std::string& what) {
  ASSERT_TRUE(t.target.defined()) << what;
  EXPECT_NEAR(t.target[0].item<double>(), x, 1e-6) << what;
  EXPECT_NEAR(t.target[1].item<double>(), y, 1e-6) << what;
  EXPECT_NEAR(t.target[2].item<double>(), 0.0, 1e-12) << what;
}

TEST(TemporalEnsembling, HandComputedPoolAndEverySwitch) {
  const ClusterTarget full = EnsembleClusterTarget(Predicted(), Evidence(), K2());
  ASSERT_EQ(full.candidates.size(0), 5);
  EXPECT_TRUE(torch::allclose(
      full.candidates,
      torch::tensor(
          {{0.0, 1.2, 0.0}, {1.0, 0.0, 0.0}, {1.1, 0.0, 0.0}, {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}},
          torch::kFloat64)));
  EXPECT_TRUE(torch::equal(full.offsets, torch::tensor({1, 1, -1, -1, 0}, torch::kInt64)));
  EXPECT_TRUE(
      torch::allclose(full.weights, torch::tensor({2.196, 1.8, 1.989, 1.8, 2.0}, torch::kFloat64)));
  EXPECT_NEAR(full.scores[0].item<double>(), 2.196, 1e-9);
  EXPECT_NEAR(full.scores[1].item<double>(), 7.589, 1e-9);
  EXPECT_EQ(full.winner, 1);  // the first of the tied x-direction candidates
  ExpectTarget(full, 7.7879 / 7.589, 0.0, "both, all switches on");
  ExpectTarget(EnsembleClusterTarget(Predicted(), Evidence(), K2().aggregation(false)),
               1.0,
               0.0,
               "winner only");
  ExpectTarget(EnsembleClusterTarget(Predicted(), Evidence(), K2().consensus(false)),
               7.7879 / 9.785,
               2.6352 / 9.785,
               "M = 1: every candidate in the average");
  ExpectTarget(EnsembleClusterTarget(Predicted(), Evidence(), K2().reliability(false)),
               4.1 / 4.0,
               0.0,
               "w = 1");
  ExpectTarget(
      EnsembleClusterTarget(Predicted(), Evidence(), K2().candidate_pool(CandidatePool::kInternal)),
      1.0,
      0.0,
      "internal only");
  ExpectTarget(
      EnsembleClusterTarget(Predicted(), Evidence(), K2().candidate_pool(CandidatePool::kExternal)),
      5.7879 / 5.589,
      0.0,
      "external only");
  // γ = 1: no temporal decay (weights 2.44, 2, 2.21, 2, 2).
  ExpectTarget(EnsembleClusterTarget(Predicted(), Evidence(), K2().time_decay(1.0)),
               (2 + 2.431 + 2 + 2) / 8.21,
               0.0,
               "gamma 1");
  // The reference's weights: min-max normalised NN distances D = [1.44, 1, 1.21, 1, |f̂| = 1].
  const double d0 = 0.44 / (0.44 + 1e-6), d2 = 0.21 / (0.44 + 1e-6);
  const double w1 = 0.9, w2 = 0.9 * (1 + d2), w3 = 0.9, w4 = 1.0;
  const ClusterTarget ref = EnsembleClusterTarget(
      Predicted(), Evidence(), K2().weight_formula(WeightFormula::kReference));
  EXPECT_NEAR(ref.weights[0].item<double>(), 0.9 * (1 + d0), 1e-9);
  ExpectTarget(ref, (w1 + 1.1 * w2 + w3 + w4) / (w1 + w2 + w3 + w4), 0.0, "reference weights");
  // τ_cos = 0.99: the x-direction candidates are exactly parallel (cosine 1) and still agree.
  const ClusterTarget strict =
      EnsembleClusterTarget(Predicted(), Evidence(), K2().cos_threshold(0.99));
  EXPECT_EQ(strict.winner, 1);
}

TEST(TemporalEnsembling, SmallClustersAbsentFramesAndZeroCandidates) {
  // K = 5 > |C| = 3: all three points become candidates (paper), or the frames are skipped
  // (reference).
  EXPECT_EQ(EnsembleClusterTarget(Predicted(), Evidence(), EnsembleOptions()).candidates.size(0),
            7);
  const ClusterTarget skipped = EnsembleClusterTarget(
      Predicted(), Evidence(), EnsembleOptions().small_clusters(SmallClusters::kSkip));
  EXPECT_EQ(skipped.candidates.size(0), 1);
  ExpectTarget(skipped, 1.0, 0.0, "only the internal candidate is left");
  // A frame where the cluster has no counterpart contributes nothing.
  std::vector<FrameEvidence> absent = Evidence();
  absent[1].displacement = torch::empty({0, 3}, torch::kFloat64);
  EXPECT_EQ(EnsembleClusterTarget(Predicted(), absent, K2()).candidates.size(0), 3);
  // External only and nothing to match: no target.
  absent[0].displacement = torch::empty({0, 3}, torch::kFloat64);
  const ClusterTarget none =
      EnsembleClusterTarget(Predicted(), absent, K2().candidate_pool(CandidatePool::kExternal));
  EXPECT_EQ(none.winner, -1);
  EXPECT_FALSE(none.target.defined());
  // A NaN row (that point found no match) is no candidate: K = 2 picks the two matched rows.
  std::vector<FrameEvidence> gated = Evidence();
  gated[0].displacement = gated[0].displacement.clone();
  gated[0].displacement[2].fill_(std::nan(""));  // (0, 1.2, 0) gone from t+1
  const ClusterTarget g = EnsembleClusterTarget(Predicted(), gated, K2());
  ASSERT_EQ(g.candidates.size(0), 5);
  EXPECT_TRUE(torch::allclose(g.candidates.slice(0, 0, 2),
                              torch::tensor({{1.0, 0.0, 0.0}, {0.8, 0.0, 0.0}}, torch::kFloat64)));
  EXPECT_TRUE(torch::isfinite(g.target).all().item<bool>());
  gated[0].displacement.fill_(
      std::nan(""));  // no match at all in t+1: only t−1's two and the internal one
  EXPECT_EQ(EnsembleClusterTarget(Predicted(), gated, K2()).candidates.size(0), 3);
  // All-zero candidates agree with nothing: the first wins and the target is zero.
  const torch::Tensor zeros = torch::zeros({3, 3}, torch::kFloat64);
  const ClusterTarget zero = EnsembleClusterTarget(zeros, {{+1, zeros}, {-1, zeros}}, K2());
  EXPECT_EQ(zero.winner, 0);
  ExpectTarget(zero, 0.0, 0.0, "all-zero pool");
}

TEST(TemporalEnsembling, GradientThroughTheInternalCandidate) {
  const torch::Tensor x =
      torch::tensor({{1.0, 0.1, 0.0}, {0.9, 0.0, 0.05}, {1.1, -0.1, 0.0}}, torch::kFloat64);
  for (const WeightFormula formula : {WeightFormula::kPaper, WeightFormula::kReference}) {
    auto f = [&](const torch::Tensor& p) {
      return (EnsembleClusterTarget(p, Evidence(), K2().weight_formula(formula)).target *
              torch::tensor({1.0, 2.0, 3.0}, torch::kFloat64))
          .sum();
    };
    // ‖f̂_C‖ near 1 sits inside the pool's distances; scaled by 3 it is their maximum, by 0.2 the
    // minimum: the reference's min-max normalisation then moves with it.
    for (double scale : {1.0, 3.0, 0.2})
      EXPECT_LT(testing::MaxGradientError(f, x * scale), 1e-6)
          << EnumName(formula) << " x" << scale;
  }
}

TEST(TemporalEnsembling, AllClustersAtOnceEqualOneByOne) {
  // Three clusters of 3, 4 and 2 points with evidence from t+1 and t−1 (the last has no t−1 match).
  torch::manual_seed(11);
  const std::vector<int64_t> start = {0, 3, 7, 9};
  const torch::Tensor pred =
      torch::randn({9, 3}, torch::kFloat64) * 0.5 + torch::tensor({1.0, 0.2, 0.0}, torch::kFloat64);
  const torch::Tensor next =
      torch::randn({9, 3}, torch::kFloat64) * 0.3 + torch::tensor({1.0, 0.0, 0.0}, torch::kFloat64);
  torch::Tensor past =
      torch::randn({9, 3}, torch::kFloat64) * 0.3 - torch::tensor({1.0, 0.0, 0.0}, torch::kFloat64);
  for (const WeightFormula formula : {WeightFormula::kPaper, WeightFormula::kReference}) {
    const EnsembleOptions o = K2().weight_formula(formula);
    ClusterEvidence e;
    e.start = start;
    e.offsets = {+1, -1};
    e.displacement = {next, past};
    std::vector<torch::Tensor> means;
    for (std::size_t c = 0; c + 1 < start.size(); ++c)
      means.push_back(pred.slice(0, start[c], start[c + 1]).mean(0));
    const EnsembleTargets all = EnsembleClusterTargets(torch::stack(means), e, o, /*details=*/true);
    ASSERT_EQ(all.details.size(), 3u);
    for (std::size_t c = 0; c + 1 < start.size(); ++c) {
      const ClusterTarget one = EnsembleClusterTarget(pred.slice(0, start[c], start[c + 1]),
                                                      {{+1, next.slice(0, start[c], start[c + 1])},
                                                       {-1, past.slice(0, start[c], start[c + 1])}},
                                                      o);
      EXPECT_TRUE(torch::allclose(all.targets[static_cast<int64_t>(c)], one.target, 1e-12, 1e-12))
          << EnumName(formula) << " cluster " << c;
      EXPECT_EQ(all.details[c].winner, one.winner);
      EXPECT_TRUE(torch::allclose(all.details[c].weights, one.weights));
    }
    EXPECT_TRUE(all.has_target.all().item<bool>());
    // The batched gradient w.r.t. the predicted flow of every point.
    auto f = [&](const torch::Tensor& p) {
      std::vector<torch::Tensor> m;
      for (std::size_t c = 0; c + 1 < start.size(); ++c)
        m.push_back(p.slice(0, start[c], start[c + 1]).mean(0));
      return (EnsembleClusterTargets(torch::stack(m), e, o).targets *
              torch::tensor({1.0, -2.0, 0.5}, torch::kFloat64))
          .sum();
    };
    EXPECT_LT(testing::MaxGradientError(f, pred), 1e-6) << EnumName(formula);
  }
  // An empty pool (external only, nothing to match) leaves that cluster without a target, at zero.
  ClusterEvidence none;
  none.start = start;
  none.offsets = {+1};
  none.displacement = {torch::Tensor()};
  const EnsembleTargets empty = EnsembleClusterTargets(
      torch::zeros({3, 3}, torch::kFloat64), none, K2().candidate_pool(CandidatePool::kExternal));
  EXPECT_FALSE(empty.has_target.any().item<bool>());
  EXPECT_EQ(empty.targets.abs().sum().item<double>(), 0.0);
}

}  // namespace
}  // namespace teflow
