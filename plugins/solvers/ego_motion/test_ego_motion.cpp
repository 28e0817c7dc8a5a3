// Tests of solver/ego_motion through the real plugin loader.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/solver.hpp"
#include "teflow/core/config.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/testing/solver_testing.hpp"

namespace {

// Shapes, determinism, empty and missing frames (teflow/testing/solver_testing.hpp).
TEFLOW_SOLVER_CONFORMANCE(EgoMotion, "ego_motion", "{}")

TEST(EgoMotion, ResidualFlowIsZeroForEveryPoint) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  auto solver =
      teflow::Registry::Global().Create<teflow::Solver>("ego_motion", teflow::ConfigNode::Map());
  teflow::Window window;
  window.points = torch::randn({17, 3});
  teflow::WindowFrame next;
  next.offset = 1;
  next.points = torch::randn({11, 3});
  window.frames.push_back(next);
  const teflow::SolverResult r = solver->Solve(window, {});
  ASSERT_EQ(r.flow.sizes(), (std::vector<int64_t>{17, 3}));
  EXPECT_EQ(r.flow.scalar_type(), torch::kFloat32);
  EXPECT_EQ(r.flow.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(solver->Needs().frames, std::vector<int>{1});
}

}  // namespace
