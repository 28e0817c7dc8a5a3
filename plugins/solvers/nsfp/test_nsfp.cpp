// Tests of solver/nsfp through the real plugin loader: the checks every fitting solver passes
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
  return teflow::Registry::Global().Create<teflow::Solver>("nsfp", options);
}

// Shapes, determinism, empty and missing frames (teflow/testing/solver_testing.hpp).
TEFLOW_SOLVER_CONFORMANCE(Nsfp, "nsfp", "{iterations: 20}")

// The loss falls below 0.2 of its start: a chamfer fit is exact up to the ambiguity within the
// point spacing.
TEST(Nsfp, RecoversAPlantedRigidTranslation) {
  teflow::testing::ExpectRecoversRigidTranslation(Make, "{iterations: 600}", 0.2);
}

TEST(Nsfp, EarlyStoppingEndsTheFitAfterPatienceIterationsWithoutImprovement) {
  teflow::testing::ExpectEarlyStoppingAsSpecified(Make);
}

TEST(Nsfp, EmptyFrameGivesTheEgoMotionAnswerAndBadOptionsAreNamed) {
  teflow::testing::ExpectEmptyAndMissingFramesHandled(Make);
}

}  // namespace
