// teflow/testing/backbone_conformance.hpp — checks every backbone plugin's test runs (header-only,
// GoogleTest): output shapes, gradients reaching every parameter from real windows, zero residual
// outside the grid, determinism and save/load, the extra outputs as named, and the error for a
// missing frame. The whole suite is one line of a plugin's test file (see
// TEFLOW_BACKBONE_CONFORMANCE at the end):
//   TEFLOW_BACKBONE_CONFORMANCE(Flow4D, "flow4d", kSmokeOptions);
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/testing/plugin_fixture.hpp"

namespace teflow::testing {

/// Windows of sample frames `frames` (history `history`, uncropped) of a 6-frame `smoke`
/// synthetic scene.
inline Batch SynthWindows(int64_t history,
                          const std::vector<int64_t>& frames = {3, 4},
                          uint64_t seed = 7) {
  const InMemoryScene scene("synth", GenerateSynthScene(SynthPresetNamed("smoke"), seed, 0, 6));
  WindowOptions options;
  options.history(history);
  Batch batch;
  for (int64_t t : frames) batch.windows.push_back(BuildWindow(scene, t, options));
  return batch;
}

/// Train-mode ForwardWithExtras + backward of Σ (flow − 0.3)² + Σ (extra − 0.3)² over the
/// floating-point extra outputs: one [N_s, 3] flow per window, and every parameter with a
/// defined, finite gradient that is non-zero unless its name contains one of `zero_allowed` (e.g.
/// a bias right before a batch norm, whose gradient is exactly zero).
inline void ExpectGradientsReachEveryParameter(Backbone& model,
                                               const Batch& batch,
                                               const std::vector<std::string>& zero_allowed = {}) {
  model.train();
  model.zero_grad();
  const BackboneOutputs out = model.ForwardWithExtras(batch);
  const auto& flow = out.flow;
  ASSERT_EQ(flow.size(), batch.size());
  torch::Tensor loss = torch::zeros({});
  for (std::size_t s = 0; s < flow.size(); ++s) {
    ASSERT_EQ(flow[s].sizes(), batch.windows[s].points.sizes());
    loss = loss + (flow[s] - 0.3).pow(2).sum();
  }
  for (const auto& [name, per_window] : out.extras) {
    for (const torch::Tensor& e : per_window)
      if (e.is_floating_point()) loss = loss + (e - 0.3).pow(2).sum();
  }
  loss.backward();
  for (const auto& item : model.named_parameters()) {
    const torch::Tensor g = item.value().grad();
    ASSERT_TRUE(g.defined()) << item.key();
    EXPECT_TRUE(torch::isfinite(g).all().item<bool>()) << item.key();
    bool allowed = false;
    for (const std::string& z : zero_allowed)
      allowed = allowed || item.key().find(z) != std::string::npos;
    if (!allowed) {
      EXPECT_GT(g.abs().max().item<double>(), 0.0) << item.key();
    }
  }
}

/// Eval mode: exactly 0 residual for window 0's points outside `range` [x0, y0, z0, x1, y1, z1]
/// (there must be some), and some non-zero residual inside.
inline void ExpectZeroResidualOutside(Backbone& model,
                                      const Batch& batch,
                                      const std::vector<double>& range) {
  model.eval();
  const auto flow = model.Forward(batch);
  const torch::Tensor p = batch.windows[0].points;
  torch::Tensor outside = torch::zeros({p.size(0)}, torch::kBool);
  for (int a = 0; a < 3; ++a)
    outside |= (p.select(1, a) < range[a]) | (p.select(1, a) >= range[a + 3]);
  ASSERT_GT(outside.sum().item<int64_t>(), 0);
  EXPECT_EQ(flow[0].index({outside}).abs().max().item<double>(), 0.0);
  EXPECT_GT(flow[0].index({~outside}).abs().max().item<double>(), 0.0);
}

/// `a` and `b` differently initialised: `a` is deterministic in eval mode, differs from `b`, and
/// `b` equals `a` after loading `a`'s serialized state.
inline void ExpectDeterministicSaveLoad(Backbone& a, Backbone& b, const Batch& batch) {
  a.eval();
  b.eval();
  const torch::Tensor before = a.Forward(batch).back();
  EXPECT_TRUE(before.equal(a.Forward(batch).back()));
  EXPECT_FALSE(before.equal(b.Forward(batch).back()));
  std::stringstream buffer;
  {
    torch::serialize::OutputArchive archive;
    a.save(archive);
    archive.save_to(buffer);
  }
  torch::serialize::InputArchive archive;
  archive.load_from(buffer);
  b.load(archive);
  EXPECT_TRUE(before.equal(b.Forward(batch).back()));
}

/// ForwardWithExtras() fills exactly the outputs ExtraOutputNames() names, each one [N_s, ...]
/// tensor per window, and its flow equals Forward()'s (eval mode).
inline void ExpectExtraOutputsAsNamed(Backbone& model, const Batch& batch) {
  model.eval();
  torch::NoGradGuard no_grad;
  const BackboneOutputs out = model.ForwardWithExtras(batch);
  std::vector<std::string> names;
  for (const auto& [name, per_window] : out.extras) {
    names.push_back(name);
    EXPECT_NO_THROW(ExtraOutput(out.extras, name, batch, "conformance"));
  }
  std::vector<std::string> declared = model.ExtraOutputNames();
  std::sort(declared.begin(), declared.end());
  EXPECT_EQ(names, declared);  // std::map keeps its keys sorted
  const auto flow = model.Forward(batch);
  ASSERT_EQ(flow.size(), out.flow.size());
  for (std::size_t s = 0; s < flow.size(); ++s) EXPECT_TRUE(flow[s].equal(out.flow[s])) << s;
}

/// Dropping window 0's last frame gives a ShapeError naming its offset.
inline void ExpectMissingFrameNamed(Backbone& model, Batch batch) {
  const int offset = batch.windows[0].frames.back().offset;
  batch.windows[0].frames.pop_back();
  try {
    model.Forward(batch);
    ADD_FAILURE() << "expected a ShapeError";
  } catch (const ShapeError& e) {
    EXPECT_NE(std::string(e.what()).find("no frame at offset " + std::to_string(offset)),
              std::string::npos)
        << e.what();
  }
}

/// The past frames a backbone reads: its deepest negative offset.
inline int64_t HistoryOf(const Backbone& model) {
  int64_t history = 0;
  for (int o : model.Needs().frames) history = std::max<int64_t>(history, -o);
  return history;
}

/// The number of parameter values of a module (the figure the references' papers and code give).
inline int64_t ParameterCount(const torch::nn::Module& model) {
  int64_t n = 0;
  for (const auto& p : model.parameters()) n += p.numel();
  return n;
}

/// Mean end-point error of `flow` against the ground truth over the moving points (residual
/// > 0.05 m/frame) of every window, and how many there are.
inline std::pair<double, int64_t> MovingPointError(const std::vector<torch::Tensor>& flow,
                                                   const Batch& batch) {
  double sum = 0;
  int64_t n = 0;
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const Window& w = batch.windows[s];
    const torch::Tensor moving = w.gt_valid & (w.gt_flow.norm(2, 1) > 0.05);
    sum += (flow[s] - w.gt_flow).norm(2, 1).masked_select(moving).sum().item<double>();
    n += moving.sum().item<int64_t>();
  }
  return {n > 0 ? sum / static_cast<double>(n) : 0.0, n};
}

/// `steps` Adam steps (lr 1e-2) of a supervised loss — the mean end-point error of the moving
/// points plus that of the static ones, each weighing the same as deflowLoss's buckets do — on
/// two windows (frames 3 and 4, with the history the model needs) of a smoke scene with ground
/// truth. Returns {zero flow's moving-point error, the trained model's}, both scored in train
/// mode: a pillar encoder's running statistics (momentum 0.01) need hundreds of steps to settle,
/// so eval mode after a few dozen would test them, not what the network learned.
inline std::pair<double, double> SupervisedStepsOnASmokeScene(Backbone& model, int steps) {
  const InMemoryScene scene("synth", GenerateSynthScene(SynthPresetNamed("smoke"), 7, 0, 6));
  WindowOptions options;
  options.history(HistoryOf(model));
  options.with_ground_truth(true);
  Batch batch;
  for (int64_t t : {3, 4}) batch.windows.push_back(BuildWindow(scene, t, options));
  std::vector<torch::Tensor> zero;
  for (const Window& w : batch.windows) zero.push_back(torch::zeros_like(w.gt_flow));
  const auto [zero_error, moving] = MovingPointError(zero, batch);
  EXPECT_GT(moving, 0) << "the smoke scene's windows hold no moving point";
  torch::optim::Adam adam(model.parameters(), torch::optim::AdamOptions(1e-2));
  model.train();
  for (int step = 0; step < steps; ++step) {
    adam.zero_grad();
    const auto flow = model.Forward(batch);
    torch::Tensor loss = torch::zeros({});
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const Window& w = batch.windows[s];
      const torch::Tensor error = (flow[s] - w.gt_flow).norm(2, 1);
      const torch::Tensor is_moving = w.gt_valid & (w.gt_flow.norm(2, 1) > 0.05);
      loss = loss + error.masked_select(is_moving).mean() +
             error.masked_select(w.gt_valid & ~is_moving).mean();
    }
    loss.backward();
    adam.step();
  }
  torch::NoGradGuard no_grad;
  return {zero_error, MovingPointError(model.Forward(batch), batch).first};
}

}  // namespace teflow::testing

/// The backbone conformance suite of the plugin under test, as five tests of `Suite`: the plugin
/// `name` built from the YAML options `yaml` (its grid, Needs().range, must leave some of the
/// smoke scene's points outside), on windows with the history it needs. `zero_allowed` ({} or a
/// std::vector<std::string>) names parameters whose gradient may be exactly zero (e.g.
/// "shortcut.bias", a bias right before a batch norm).
#define TEFLOW_BACKBONE_CONFORMANCE(Suite, name, yaml, zero_allowed)                          \
  TEST(Suite, ConformanceEveryParameterReceivesAGradientFromRealWindows) {                    \
    const std::vector<std::string> zero = zero_allowed;                                       \
    torch::manual_seed(1);                                                                    \
    auto model = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);           \
    ::teflow::testing::ExpectGradientsReachEveryParameter(                                    \
        *model, ::teflow::testing::SynthWindows(::teflow::testing::HistoryOf(*model)), zero); \
  }                                                                                           \
  TEST(Suite, ConformancePointsOutsideTheGridGetZeroResidual) {                               \
    auto model = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);           \
    ::teflow::testing::ExpectZeroResidualOutside(                                             \
        *model,                                                                               \
        ::teflow::testing::SynthWindows(::teflow::testing::HistoryOf(*model)),                \
        model->Needs().range);                                                                \
  }                                                                                           \
  TEST(Suite, ConformanceSaveLoadRoundTripAndDeterminism) {                                   \
    torch::manual_seed(2);                                                                    \
    auto a = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);               \
    torch::manual_seed(3);                                                                    \
    auto b = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);               \
    ::teflow::testing::ExpectDeterministicSaveLoad(                                           \
        *a, *b, ::teflow::testing::SynthWindows(::teflow::testing::HistoryOf(*a)));           \
  }                                                                                           \
  TEST(Suite, ConformanceExtraOutputsAreTheNamedOnesPerPoint) {                               \
    auto model = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);           \
    ::teflow::testing::ExpectExtraOutputsAsNamed(                                             \
        *model, ::teflow::testing::SynthWindows(::teflow::testing::HistoryOf(*model)));       \
  }                                                                                           \
  TEST(Suite, ConformanceAMissingFrameIsNamed) {                                              \
    auto model = ::teflow::testing::MakeTestPlugin<::teflow::Backbone>(name, yaml);           \
    ::teflow::testing::ExpectMissingFrameNamed(                                               \
        *model, ::teflow::testing::SynthWindows(::teflow::testing::HistoryOf(*model)));       \
  }
