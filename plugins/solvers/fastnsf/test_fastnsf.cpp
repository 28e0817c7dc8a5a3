// Tests of solver/fastnsf through the real plugin loader: the checks every fitting solver passes
// (teflow/testing/solver_testing.hpp) on a synthetic pair with a known rigid motion.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/solver.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/testing/solver_testing.hpp"

namespace {

std::shared_ptr<teflow::Solver> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  teflow::ConfigNode options = teflow::ParseYaml(yaml, "test.yaml");
  options.SetPaths("model.options");
  return teflow::Registry::Global().Create<teflow::Solver>("fastnsf", options);
}

// Shapes, determinism, empty and missing frames (teflow/testing/solver_testing.hpp).
TEFLOW_SOLVER_CONFORMANCE(FastNsf, "fastnsf", "{iterations: 20}")

// The loss falls below 0.3 of its start: its floor is the distance from each point to the centre of
// the cell it occupies in frame t+1, about 0.05 m on 0.1 m cells, against 0.26 m at the start.
TEST(FastNsf, RecoversAPlantedRigidTranslation) {
  teflow::testing::ExpectRecoversRigidTranslation(Make, "{iterations: 600}", 0.3);
}

TEST(FastNsf, EarlyStoppingEndsTheFitAfterPatienceIterationsWithoutImprovement) {
  teflow::testing::ExpectEarlyStoppingAsSpecified(Make);
}

TEST(FastNsf, EmptyFrameGivesTheEgoMotionAnswerAndBadOptionsAreNamed) {
  teflow::testing::ExpectEmptyAndMissingFramesHandled(Make);
}

}  // namespace
