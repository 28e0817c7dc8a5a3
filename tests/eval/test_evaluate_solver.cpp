// A solver over evaluation frames (teflow/eval/evaluate_solver.hpp): the same numbers as a backbone
// giving the same flow, the per-window seed, the runtime values, and the errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "../framework/test_helpers.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/eval/evaluate_solver.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/tool_defaults.hpp"

namespace teflow {
namespace {

using test::ErrorOf;

// Residual 0.3 m/frame along y everywhere; reports 7 iterations; records what the generator gives
// at the start of every window.
class ConstantSolver final : public Solver {
 public:
  SolverNeeds Needs() const override { return {}; }
  SolverResult Solve(const Window& w, const SolverContext&) override {
    first_draws.push_back(torch::rand({1}).item<double>());
    SolverResult r;
    r.flow = torch::zeros({w.points.size(0), 3});
    r.flow.select(1, 1).fill_(0.3);
    r.iterations = 7;
    return r;
  }
  std::vector<double> first_draws;
};

class ConstantBackbone final : public Backbone {
 public:
  BackboneNeeds Needs() const override { return BackboneNeeds::ForFrames(2); }
  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    std::vector<torch::Tensor> out;
    for (const Window& w : batch.windows) {
      torch::Tensor flow = torch::zeros({w.points.size(0), 3});
      flow.select(1, 1).fill_(0.3);
      out.push_back(flow);
    }
    return out;
  }
};

class WrongShapeSolver final : public Solver {
 public:
  SolverNeeds Needs() const override { return {}; }
  SolverResult Solve(const Window& w, const SolverContext&) override {
    return {torch::zeros({w.points.size(0) + 1, 3}), 0, {}};
  }
};

class EvaluateSolverTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    LoadSessionPlugins({});
    scene_ = std::make_unique<InMemoryScene>(
        "scene-0", GenerateSynthScene(SynthPresetNamed("smoke"), 42069, 0, 6));
  }
  static void TearDownTestSuite() { scene_.reset(); }
  static std::unique_ptr<InMemoryScene> scene_;
};
std::unique_ptr<InMemoryScene> EvaluateSolverTest::scene_;

TEST_F(EvaluateSolverTest, ScoresLikeABackboneGivingTheSameFlowAndReportsRuntime) {
  const WindowOptions window = WindowsForSolver({});
  const std::vector<EvalFrame> frames = EvalFrames({scene_.get()}, 0);
  ConstantSolver solver;
  const EvalRequest request{frames, window, LoadToolDefaults().metrics, "constant", {}, nullptr};
  const EvalReport solved = EvaluateSolver(solver, {}, 5, request);
  ConstantBackbone backbone;
  const EvalReport learned = EvaluateBackbone(backbone, request);
  ASSERT_EQ(solved.frames, static_cast<int64_t>(frames.size()));
  int compared = 0;
  for (const MetricValue& v : learned.values) {
    if (v.key.rfind("runtime.", 0) == 0 || std::isnan(v.value)) continue;
    EXPECT_DOUBLE_EQ(solved.Value(v.key), v.value) << v.key;
    ++compared;
  }
  EXPECT_GT(compared, 10);
  EXPECT_GT(solved.Value("threeway_epe.epe_bs"), 0.25);  // 0.3 m on the static background
  EXPECT_GT(solved.Value("runtime.seconds_per_frame"), 0.0);
  EXPECT_DOUBLE_EQ(solved.Value("runtime.seconds_per_157_frames"),
                   157.0 * solved.Value("runtime.seconds_per_frame"));
  EXPECT_DOUBLE_EQ(solved.Value("runtime.iterations_per_frame"), 7.0);
  EXPECT_TRUE(
      std::isnan(learned.Value("runtime.iterations_per_frame")));  // a backbone reports none
}

TEST_F(EvaluateSolverTest, TheKthWindowStartsFromSeedPlusK) {
  const WindowOptions window = WindowsForSolver({});
  const std::vector<EvalFrame> frames = EvalFrames({scene_.get()}, 0);
  ConstantSolver solver;
  EvaluateSolver(
      solver, {}, 100, {frames, window, {MetricRequest{"threeway_epe"}}, "seeded", {}, nullptr});
  ASSERT_EQ(solver.first_draws.size(), frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    torch::manual_seed(100 + k);
    EXPECT_DOUBLE_EQ(solver.first_draws[k], torch::rand({1}).item<double>()) << "window " << k;
  }
}

TEST_F(EvaluateSolverTest, WrongShapesAndMissingNextFrameAreNamed) {
  WrongShapeSolver wrong;
  const std::string e = ErrorOf<ShapeError>([&] {
    EvaluateSolver(wrong,
                   {},
                   0,
                   {EvalFrames({scene_.get()}, 0),
                    WindowsForSolver({}),
                    {MetricRequest{"threeway_epe"}},
                    "wrong",
                    {},
                    nullptr});
  });
  EXPECT_NE(e.find("scene-0 frame 0"), std::string::npos) << e;
  EXPECT_NE(e.find("expected [N, 3]"), std::string::npos) << e;
  SolverNeeds history_only;
  history_only.frames = {-1};
  EXPECT_NE(ErrorOf<ConfigError>([&] { WindowsForSolver(history_only); }).find("must contain +1"),
            std::string::npos);
  SolverNeeds deep;
  deep.frames = {1, -1, -2};
  deep.range = {-10, -10, -3, 10, 10, 3};
  const WindowOptions w = WindowsForSolver(deep);
  EXPECT_EQ(w.history(), 2);
  EXPECT_FALSE(w.with_labels());
  EXPECT_FALSE(w.with_ground_truth());
  EXPECT_EQ(w.range().size(), 6u);
}

}  // namespace
}  // namespace teflow
