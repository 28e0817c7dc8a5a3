// solver/nearest_flow (the worked example of docs/writing-a-plugin.md): hand-made matches, the
// distance bound, the static scatter of the rigid pair, empty and missing frames, the option error.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/solver.hpp"
#include "teflow/core/error.hpp"
#include "teflow/testing/solver_testing.hpp"

namespace {

std::shared_ptr<teflow::Solver> Make(const std::string& yaml) {
  return teflow::testing::MakeTestPlugin<teflow::Solver>("nearest_flow", yaml);
}

// Shapes, determinism, empty and missing frames (teflow/testing/solver_testing.hpp).
TEFLOW_SOLVER_CONFORMANCE(NearestFlow, "nearest_flow", "{}")

teflow::Window Pair(const torch::Tensor& p0, const torch::Tensor& p1) {
  teflow::Window window;
  window.scene = "hand";
  window.points = p0;
  teflow::WindowFrame next;
  next.offset = 1;
  next.points = p1;
  window.frames.push_back(next);
  return window;
}

TEST(NearestFlow, EachPointMovesToItsNearestNextPointWithinTheBound) {
  // p0 = (0,0,0) → nearest (0.3,0,0); (5,0,0) → (5,0.4,0); (20,0,0): nearest is 3 m away > 1 m.
  const torch::Tensor p0 = torch::tensor({{0.f, 0.f, 0.f}, {5.f, 0.f, 0.f}, {20.f, 0.f, 0.f}});
  const torch::Tensor p1 = torch::tensor({{0.3f, 0.f, 0.f}, {5.f, 0.4f, 0.f}, {23.f, 0.f, 0.f}});
  const teflow::SolverResult r = Make("{}")->Solve(Pair(p0, p1), {});
  const torch::Tensor expected =
      torch::tensor({{0.3f, 0.f, 0.f}, {0.f, 0.4f, 0.f}, {0.f, 0.f, 0.f}});
  EXPECT_TRUE(torch::allclose(r.flow, expected)) << r.flow;
  EXPECT_EQ(r.iterations, 0);
  // A bound of 4 m matches the third point too.
  const teflow::SolverResult wide = Make("{max_distance: 4}")->Solve(Pair(p0, p1), {});
  EXPECT_NEAR(wide.flow[2][0].item<double>(), 3.0, 1e-6);
}

TEST(NearestFlow, TheStaticScatterOfARigidPairStaysStill) {
  const auto pair = teflow::testing::RigidPair(torch::tensor({0.6f, 0.3f, 0.0f}));
  const teflow::SolverResult r = Make("{}")->Solve(pair.window, {});
  ASSERT_EQ(r.flow.sizes(), (std::vector<int64_t>{600, 3}));
  EXPECT_LT(teflow::testing::MeanEpe(r.flow, pair.truth, pair.moving.logical_not()), 0.05);
}

TEST(NearestFlow, EmptyAndMissingFrames) {
  auto solver = Make("{}");
  const torch::Tensor p0 = torch::rand({5, 3});
  const teflow::SolverResult empty = solver->Solve(Pair(p0, torch::zeros({0, 3})), {});
  EXPECT_TRUE(empty.flow.equal(torch::zeros({5, 3})));
  teflow::Window alone;
  alone.scene = "alone";
  alone.points = p0;
  EXPECT_THROW(solver->Solve(alone, {}), teflow::ShapeError);
  EXPECT_THROW(Make("{max_distance: -1}"), teflow::ConfigError);
  EXPECT_THROW(Make("{point_cloud_range: [1, 2]}"), teflow::ConfigError);
}

}  // namespace
