// The fused relu(batch_norm(x) + residual) of SparseBatchNormImpl::forward_relu against LibTorch's
// batch_norm, add and relu (the same layer with fusion off): values, running statistics,
// num_batches_tracked and the gradients of x, γ, β and the residual, in training and eval mode,
// with and without a residual, at the backbones' widths, and for a channel whose mean is far
// larger than its spread (the one-pass variance); and forward_relu_segments (row ranges with
// their own statistics, one call) against forward_relu called once per range.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/nn/sparse_batch_norm.hpp"

namespace {

using teflow::sparse::SparseBatchNorm;

struct Outcome {
  torch::Tensor y, dx, dweight, dbias, dresidual, running_mean, running_var, batches;
};

// A layer with γ, β and running statistics drawn from seed 5 (the same for every call).
SparseBatchNorm SeededLayer(int64_t c,
                            double eps = 1e-5,
                            double momentum = 0.1,
                            bool per_window = false) {
  torch::manual_seed(5);
  SparseBatchNorm bn(c, eps, momentum, per_window);
  torch::NoGradGuard no_grad;
  bn->bn->weight.uniform_(0.5, 1.5);
  bn->bn->bias.uniform_(-0.5, 0.5);
  bn->bn->running_mean.uniform_(-1, 1);
  bn->bn->running_var.uniform_(0.5, 2);
  return bn;
}

Outcome Normalise(bool fused,
                  bool training,
                  const torch::Tensor& x0,
                  const torch::Tensor& residual0,
                  const torch::Tensor& probe) {
  teflow::sparse::SetFusedNormalisation(fused);
  SparseBatchNorm bn = SeededLayer(x0.size(1));
  bn->train(training);
  torch::Tensor x = x0.clone().requires_grad_(true);
  torch::Tensor residual =
      residual0.defined() ? residual0.clone().requires_grad_(true) : torch::Tensor();
  torch::Tensor y = bn->forward_relu(x, residual);
  (y * probe).sum().backward();
  teflow::sparse::SetFusedNormalisation(true);
  return {y.detach(),
          x.grad(),
          bn->bn->weight.grad(),
          bn->bn->bias.grad(),
          residual.defined() ? residual.grad() : torch::Tensor(),
          bn->bn->running_mean.clone(),
          bn->bn->running_var.clone(),
          bn->bn->num_batches_tracked.clone()};
}

void ExpectNear(const torch::Tensor& a, const torch::Tensor& b, const std::string& what) {
  ASSERT_EQ(a.defined(), b.defined()) << what;
  if (!a.defined()) return;
  const double scale = std::max(b.abs().max().item<double>(), 1e-12);
  EXPECT_LT((a - b).abs().max().item<double>() / scale, 1e-5) << what;
}

TEST(BatchNormRelu, FusedEqualsBatchNormAddRelu) {
  for (bool training : {true, false}) {
    for (bool with_residual : {false, true}) {
      for (int64_t c : {8, 16, 32, 40, 3}) {
        for (int64_t n : {3001, 50}) {
          torch::manual_seed(c);
          const torch::Tensor x = torch::randn({n, c}) * 2 + 0.3;
          const torch::Tensor residual = with_residual ? torch::randn({n, c}) : torch::Tensor();
          const torch::Tensor probe = torch::randn({n, c});
          const Outcome fused = Normalise(true, training, x, residual, probe);
          const Outcome plain = Normalise(false, training, x, residual, probe);
          const std::string what = std::string(training ? "train" : "eval") +
                                   (with_residual ? " +residual" : "") + " C=" + std::to_string(c) +
                                   " N=" + std::to_string(n);
          ExpectNear(fused.y, plain.y, what + " y");
          ExpectNear(fused.dx, plain.dx, what + " dx");
          ExpectNear(fused.dweight, plain.dweight, what + " dweight");
          ExpectNear(fused.dbias, plain.dbias, what + " dbias");
          ExpectNear(fused.dresidual, plain.dresidual, what + " dresidual");
          ExpectNear(fused.running_mean, plain.running_mean, what + " running_mean");
          ExpectNear(fused.running_var, plain.running_var, what + " running_var");
          EXPECT_TRUE(fused.batches.equal(plain.batches)) << what;
          // About half the outputs are clipped: the ReLU is really applied.
          if (n < 1000) continue;
          const double zeros = (fused.y == 0).to(torch::kFloat64).mean().item<double>();
          EXPECT_GT(zeros, 0.2) << what;
          EXPECT_LT(zeros, 0.8) << what;
        }
      }
    }
  }
}

// At 20k–200k sites (the backbones' finest levels) against float64: LibTorch's float batch norm
// drifts as its float sums grow, the fused one, which adds blocks of 256 float rows in float64,
// stays within 1e-6.
TEST(BatchNormRelu, FusedStaysExactAtManySitesAgainstFloat64) {
  for (int64_t n : {20000, 200000}) {
    torch::manual_seed(16);
    const int64_t c = 16;
    const torch::Tensor x = torch::randn({n, c}) * 2 + 0.3;
    const torch::Tensor r = torch::randn({n, c});
    const torch::Tensor probe = torch::randn({n, c});
    const Outcome fused = Normalise(true, true, x, r, probe);
    SparseBatchNorm bn = SeededLayer(c);
    bn->to(torch::kFloat64);
    bn->train();
    teflow::sparse::SetFusedNormalisation(false);
    const torch::Tensor xd = x.to(torch::kFloat64).requires_grad_(true);
    const torch::Tensor y = torch::relu(bn->forward(xd) + r.to(torch::kFloat64));
    (y * probe.to(torch::kFloat64)).sum().backward();
    teflow::sparse::SetFusedNormalisation(true);
    const auto rel = [](const torch::Tensor& a, const torch::Tensor& b) {
      return ((a.to(torch::kFloat64) - b).abs().max() / b.abs().max()).item<double>();
    };
    const std::string what = "N=" + std::to_string(n);
    EXPECT_LT(rel(fused.y, y.detach()), 1e-6) << what;
    EXPECT_LT(rel(fused.dweight, bn->bn->weight.grad()), 1e-6) << what;
    EXPECT_LT(rel(fused.dbias, bn->bn->bias.grad()), 1e-6) << what;
    EXPECT_LT(rel(fused.running_var, bn->bn->running_var), 1e-6) << what;
    EXPECT_LT(rel(fused.running_mean, bn->bn->running_mean), 1e-6) << what;
    // dx where the ReLU's input is not within rounding of 0 (there float64 and float32 may differ
    // in which side they are on).
    const torch::Tensor clear =
        (y.detach() > 1e-4) | (bn->forward(xd).detach() + r.to(torch::kFloat64) < -1e-4);
    EXPECT_LT(rel(fused.dx.masked_select(clear), xd.grad().masked_select(clear)), 1e-5) << what;
  }
}

TEST(BatchNormRelu, ALargeMeanKeepsTheVarianceExact) {
  torch::manual_seed(3);
  const torch::Tensor x = torch::randn({5000, 8}) * 0.01 + 1000.0;
  const torch::Tensor probe = torch::randn({5000, 8});
  SparseBatchNorm probe_layer = SeededLayer(8);  // the running statistics Run starts from
  const Outcome fused = Normalise(true, true, x, torch::Tensor(), probe);
  // running_var ← 0.9·running_var + 0.1·unbiased batch variance, the variance in float64 of the
  // same float32 values (σ² = 1e-4 beside μ² = 1e6: a naive Σx² − Nμ² in float loses it all).
  const torch::Tensor var = x.to(torch::kFloat64).var(0, /*unbiased=*/true);
  const torch::Tensor expected = probe_layer->bn->running_var.to(torch::kFloat64) * 0.9 + var * 0.1;
  EXPECT_LT(
      ((fused.running_var.to(torch::kFloat64) - expected) / expected).abs().max().item<double>(),
      1e-4);
  // Normalised outputs of unit scale (float32 μ carries ~3e-5 of the 1e-2 spread, ~3e-3 of y).
  const torch::Tensor xh = (x.to(torch::kFloat64) - x.to(torch::kFloat64).mean(0)) /
                           (x.to(torch::kFloat64).var(0, false) + 1e-5).sqrt();
  const torch::Tensor y = torch::relu(xh * probe_layer->bn->weight.to(torch::kFloat64) +
                                      probe_layer->bn->bias.to(torch::kFloat64));
  EXPECT_LT((fused.y.to(torch::kFloat64) - y).abs().max().item<double>(), 1e-2);
}

TEST(BatchNormRelu, TooFewRowsAndEmptyInputsUseThePlainPath) {
  SparseBatchNorm bn(4);
  bn->train();
  const torch::Tensor one = torch::randn({1, 4});
  const torch::Tensor y = bn->forward_relu(one);  // one site: the running statistics normalise
  EXPECT_EQ(y.sizes(), one.sizes());
  EXPECT_GE(y.min().item<float>(), 0.0f);
  EXPECT_EQ(bn->forward_relu(torch::zeros({0, 4})).size(0), 0);
}

// Row ranges with their own statistics in one call (the pillar encoder's frames) against the
// plain layer called once per range in turn: the ranges' order sets the running statistics, a
// range of one row (training) or none takes the running statistics as they stand. (The one-row
// range comes last: LibTorch's eval-mode batch norm reads the running variance again in its
// backward, so a later range's update would change that range's reference gradient; the fused
// function keeps the statistics it normalised with.)
TEST(BatchNormRelu, SegmentsEqualOneCallPerSegment) {
  const std::vector<int64_t> rows = {3001, 0, 50, 2000, 2, 1};
  int64_t n = 0;
  for (int64_t r : rows) n += r;
  for (bool training : {true, false}) {
    for (int64_t c : {8, 3}) {
      torch::manual_seed(c + 100);
      // Each range with its own mean and spread, so per-range statistics differ from pooled ones.
      std::vector<torch::Tensor> parts;
      for (std::size_t k = 0; k < rows.size(); ++k)
        parts.push_back(torch::randn({rows[k], c}) * (1.0 + static_cast<double>(k)) +
                        static_cast<double>(k) - 2.0);
      const torch::Tensor x0 = torch::cat(parts);
      const torch::Tensor probe = torch::randn({n, c});
      Outcome got[2];
      for (bool segmented : {true, false}) {
        SparseBatchNorm bn = SeededLayer(c, 1e-3, 0.01, /*per_window=*/true);
        bn->train(training);
        torch::Tensor x = x0.clone().requires_grad_(true);
        torch::Tensor y;
        if (segmented) {
          y = bn->forward_relu_segments(x, rows);
        } else {  // LibTorch's ops, one call per range
          teflow::sparse::SetFusedNormalisation(false);
          std::vector<torch::Tensor> ys;
          int64_t first = 0;
          for (int64_t r : rows) {
            ys.push_back(bn->forward_relu(x.narrow(0, first, r)));
            first += r;
          }
          y = torch::cat(ys);
          teflow::sparse::SetFusedNormalisation(true);
        }
        (y * probe).sum().backward();
        got[segmented ? 0 : 1] = {y.detach(),
                                  x.grad(),
                                  bn->bn->weight.grad(),
                                  bn->bn->bias.grad(),
                                  torch::Tensor(),
                                  bn->bn->running_mean.clone(),
                                  bn->bn->running_var.clone(),
                                  bn->bn->num_batches_tracked.clone()};
      }
      const std::string what = std::string(training ? "train" : "eval") + " C=" + std::to_string(c);
      ExpectNear(got[0].y, got[1].y, what + " y");
      ExpectNear(got[0].dx, got[1].dx, what + " dx");
      ExpectNear(got[0].dweight, got[1].dweight, what + " dweight");
      ExpectNear(got[0].dbias, got[1].dbias, what + " dbias");
      ExpectNear(got[0].running_mean, got[1].running_mean, what + " running_mean");
      ExpectNear(got[0].running_var, got[1].running_var, what + " running_var");
      EXPECT_TRUE(got[0].batches.equal(got[1].batches)) << what;
      // Four ranges of ≥ 2 rows train: the counter moves four times.
      EXPECT_EQ(got[0].batches.item<int64_t>(), training ? 4 : 0) << what;
      // Pooled statistics would give other values: the ranges are really normalised apart.
      SparseBatchNorm pooled = SeededLayer(c, 1e-3, 0.01, true);
      if (training) {
        EXPECT_GT((pooled->forward_relu(x0).detach() - got[0].y).abs().max().item<double>(), 0.1)
            << what;
      }
    }
  }
  SparseBatchNorm bn(4, 1e-5, 0.1, true);
  EXPECT_THROW(bn->forward_relu_segments(torch::randn({5, 4}), {2, 2}), c10::Error);
}

}  // namespace
