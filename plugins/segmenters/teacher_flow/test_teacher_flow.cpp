// Tests of segmenter/teacher_flow through the real plugin loader, with the solvers built beside it
// (solver/ego_motion, solver/icpflow): the stored label is the absolute flow of every point in
// OpenSceneFlow's prediction convention, and a training window built from it (stored_flow) carries
// exactly the solver's answer on that window.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "teflow/api/segmenter.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/api/window_needs.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/geometry/rigid.hpp"

namespace {

void LoadPlugins() {
  const std::filesystem::path dir = std::filesystem::path(TEFLOW_PLUGIN_FILE).parent_path();
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  teflow::PluginLoader::Global().LoadLibrary((dir / "libteflow_solver_ego_motion.so").string());
  teflow::PluginLoader::Global().LoadLibrary((dir / "libteflow_solver_icpflow.so").string());
}

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  LoadPlugins();
  return teflow::Registry::Global().Create<teflow::Segmenter>("teacher_flow",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

teflow::InMemoryScene Scene() {
  return teflow::InMemoryScene(
      "teacher", teflow::GenerateSynthScene(teflow::SynthPresetNamed("smoke"), 42069, 0, 4));
}

TEST(TeacherFlow, EgoMotionTeacherStoresThePoseFlowOfEveryPointAndZerosForTheLastFrame) {
  const teflow::InMemoryScene scene = Scene();
  const auto teacher = Make("{solver: {name: ego_motion}, key: ego}");
  EXPECT_EQ(teacher->Produces(), std::vector<std::string>{"ego"});
  teflow::SceneLabels labels(scene.size());
  teacher->Label(scene, labels, {});
  for (int64_t t = 0; t + 1 < scene.size(); ++t) {
    const teflow::Frame f = scene.Read(t);
    const torch::Tensor expected = teflow::PoseFlow(f.points, f.pose, scene.Read(t + 1).pose);
    EXPECT_TRUE(torch::allclose(labels.At(t, "ego"), expected, 0, 1e-6)) << "frame " << t;
  }
  EXPECT_EQ(labels.At(scene.size() - 1, "ego").abs().sum().item<float>(), 0.0f);
}

// ICP-Flow as the teacher: the window a trainer builds with stored_flow holds, at every point,
// the residual ICP-Flow gives on the evaluator's window of that frame (same seed, same crop).
TEST(TeacherFlow, TrainingWindowsCarryTheSolversAnswer) {
  const teflow::InMemoryScene scene = Scene();
  const std::string options = "{point_cloud_range: [-20, -20, -3, 20, 20, 3]}";
  const auto teacher = Make("{solver: {name: icpflow, options: " + options + "}, seed: 7}");
  teflow::SceneLabels labels(scene.size());
  teacher->Label(scene, labels, {});
  const teflow::LabelledScene labelled(scene, labels);
  const auto solver = teflow::Registry::Global().Create<teflow::Solver>(
      "icpflow", teflow::ParseYaml(options, "test.yaml"));
  const teflow::WindowOptions evaluated = teflow::WindowsForSolver(solver->Needs());
  EXPECT_EQ(evaluated.range(), (std::vector<double>{-20, -20, -3, 20, 20, 3}));
  double moved = 0.0;
  for (int64_t t : {0, 2}) {
    const teflow::Window w = teflow::BuildWindow(scene, t, evaluated);
    torch::manual_seed(static_cast<uint64_t>(7 + t));
    const torch::Tensor answer = solver->Solve(w, {}).flow;
    teflow::WindowOptions training = evaluated;
    training.stored_flow("teacher");
    const teflow::Window trained = teflow::BuildWindow(labelled, t, training);
    ASSERT_TRUE(torch::equal(trained.point_index, w.point_index));
    EXPECT_LT((trained.stored_flow - answer).abs().max().item<float>(), 1e-5) << "frame " << t;
    moved += answer.norm(2, 1).gt(0.05).sum().item<double>();
  }
  EXPECT_GT(moved, 0.0);  // the teacher moved something, so the comparison is not of zeros
}

TEST(TeacherFlow, BadOptionsAreNamed) {
  EXPECT_THROW(Make("{key: dufo}"), teflow::ConfigError);
  EXPECT_THROW(Make("{solver: {name: no_such_solver}}"), teflow::PluginNotFoundError);
}

}  // namespace
