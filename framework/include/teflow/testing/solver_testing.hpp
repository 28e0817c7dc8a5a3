// teflow/testing/solver_testing.hpp — helpers for solver plugin tests (header-only).
//
// RigidPair(translation): a window with known motion — a static scatter of 400 points in
// [−10, 10] × [−10, 10] × [0, 2] m and a Gaussian blob of 200 points (σ 0.5 m around (3, 0, 1))
// that moves by `translation` ([3] float32); frame t+1 holds the same points moved (exact
// correspondences exist). `truth` is the residual flow, `moving` marks the blob.
//
// The checks every fitting solver (NSFP, FastNSF, ...) passes, given a factory from YAML options
// (e.g. "{iterations: 600}") to a solver; GoogleTest assertions inside:
//   ExpectRecoversRigidTranslation(make, options, loss_fraction): with the blob moved by
//     (0.6, 0.3, 0) m (0.67 m; a zero answer has EPE 0.67 there) the mean EPE is < 0.15 m on the
//     blob and < 0.10 m on the static scatter, and the best loss is below loss_fraction × the
//     first;
//   ExpectEarlyStoppingAsSpecified(make): with min_delta 1000 no iteration improves, so patience 7
//     stops after exactly 1 + 7 evaluations; patience 0 runs every one of 25 iterations;
//   ExpectEmptyAndMissingFramesHandled(make): an empty frame t+1 gives zero residual flow and no
//     iteration, a window without frame t+1 a ShapeError, early_patience −1 a ConfigError naming
//     it.
// and the checks every solver passes, fitting or not, in one line of its test file:
//   TEFLOW_SOLVER_CONFORMANCE(Nsfp, "nsfp", "{iterations: 20}")
//     [N, 3] float32 for the rigid pair, the same answer twice under one seed, zero residual flow
//     and no iteration for an empty frame t+1, and a ShapeError without frame t+1.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <string>

#include "teflow/api/solver.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/batch.hpp"
#include "teflow/testing/plugin_fixture.hpp"

namespace teflow::testing {

struct RigidPairCase {
  Window window;
  torch::Tensor truth;   ///< [600, 3] float32 residual flow
  torch::Tensor moving;  ///< [600] bool, true on the blob
};

inline RigidPairCase RigidPair(const torch::Tensor& translation, uint64_t seed = 3) {
  torch::manual_seed(seed);
  const torch::Tensor background = torch::rand({400, 3}) * torch::tensor({20.0f, 20.0f, 2.0f}) -
                                   torch::tensor({10.0f, 10.0f, 0.0f});
  const torch::Tensor blob = torch::randn({200, 3}) * 0.5f + torch::tensor({3.0f, 0.0f, 1.0f});
  RigidPairCase pair;
  pair.window.scene = "rigid-pair";
  pair.window.points = torch::cat({background, blob});
  pair.moving = torch::cat({torch::zeros({400}, torch::kBool), torch::ones({200}, torch::kBool)});
  pair.truth = torch::zeros({600, 3});
  pair.truth.index_put_({pair.moving}, translation.to(torch::kFloat32).expand({200, 3}));
  WindowFrame next;
  next.offset = 1;
  next.points = pair.window.points + pair.truth;
  pair.window.frames.push_back(next);
  return pair;
}

/// Mean end-point error of `flow` against `truth` over the rows `mask` selects.
inline double MeanEpe(const torch::Tensor& flow,
                      const torch::Tensor& truth,
                      const torch::Tensor& mask) {
  return (flow - truth).index({mask}).norm(2, 1).mean().item<double>();
}

using SolverFactory = std::function<std::shared_ptr<Solver>(const std::string& yaml_options)>;

inline void ExpectRecoversRigidTranslation(const SolverFactory& make,
                                           const std::string& options,
                                           double loss_fraction) {
  const RigidPairCase pair = RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  const auto solver = make(options);
  torch::manual_seed(1);
  const SolverResult r = solver->Solve(pair.window, {});
  ASSERT_EQ(r.flow.sizes(), (std::vector<int64_t>{600, 3}));
  EXPECT_LT(MeanEpe(r.flow, pair.truth, pair.moving), 0.15);
  EXPECT_LT(MeanEpe(r.flow, pair.truth, pair.moving.logical_not()), 0.10);
  ASSERT_FALSE(r.losses.empty());
  EXPECT_LT(*std::min_element(r.losses.begin(), r.losses.end()), loss_fraction * r.losses.front());
}

inline void ExpectEarlyStoppingAsSpecified(const SolverFactory& make) {
  const RigidPairCase pair = RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  torch::manual_seed(1);
  const SolverResult stopped =
      make("{iterations: 100, early_patience: 7, min_delta: 1000}")->Solve(pair.window, {});
  EXPECT_EQ(stopped.iterations, 8);
  torch::manual_seed(1);
  const SolverResult full = make("{iterations: 25, early_patience: 0}")->Solve(pair.window, {});
  EXPECT_EQ(full.iterations, 25);
  EXPECT_EQ(full.losses.size(), 25u);
}

inline void ExpectEmptyAndMissingFramesHandled(const SolverFactory& make) {
  RigidPairCase pair = RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  pair.window.frames[0].points = torch::zeros({0, 3});
  const SolverResult r = make("{}")->Solve(pair.window, {});
  EXPECT_EQ(r.flow.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(r.iterations, 0);
  try {
    make("{early_patience: -1}");
    ADD_FAILURE() << "early_patience -1 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("early_patience"), std::string::npos) << e.what();
  }
  pair.window.frames.clear();
  EXPECT_THROW(make("{}")->Solve(pair.window, {}), ShapeError);
}

inline void ExpectSolverConformance(const SolverFactory& make, const std::string& options) {
  RigidPairCase pair = RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  const auto solver = make(options);
  torch::manual_seed(11);
  const SolverResult first = solver->Solve(pair.window, {});
  ASSERT_EQ(first.flow.sizes(), (std::vector<int64_t>{600, 3}));
  EXPECT_EQ(first.flow.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::isfinite(first.flow).all().item<bool>());
  torch::manual_seed(11);
  EXPECT_TRUE(first.flow.equal(make(options)->Solve(pair.window, {}).flow));
  pair.window.frames[0].points = torch::zeros({0, 3});
  const SolverResult empty = solver->Solve(pair.window, {});
  ASSERT_EQ(empty.flow.sizes(), (std::vector<int64_t>{600, 3}));
  EXPECT_EQ(empty.flow.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(empty.iterations, 0);
  pair.window.frames.clear();
  EXPECT_THROW(solver->Solve(pair.window, {}), ShapeError);
}

}  // namespace teflow::testing

/// The solver conformance suite of the plugin under test (`name`, YAML options `yaml`) as one test
/// of `Suite`.
#define TEFLOW_SOLVER_CONFORMANCE(Suite, name, yaml)                                 \
  TEST(Suite, ConformanceShapesDeterminismAndEmptyAndMissingFrames) {                \
    ::teflow::testing::ExpectSolverConformance(                                      \
        [](const std::string& options) {                                             \
          return ::teflow::testing::MakeTestPlugin<::teflow::Solver>(name, options); \
        },                                                                           \
        yaml);                                                                       \
  }
