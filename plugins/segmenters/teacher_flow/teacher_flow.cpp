// segmenter/teacher_flow — a solver's flow of every frame as a label: the teacher of ZeroFlow-style
// distillation (Vedder et al., ICLR 2024: NSFP's flows on the train split, learned by a
// feed-forward network with supervisor/pseudo_labels).
//
// For each frame t with a next frame: the window the evaluator would give the solver (frame t
// ego-compensated into t+1, ground removed, cropped to the solver's point_cloud_range; see
// eval/evaluate_solver.hpp), the torch generator seeded with seed + t, and the solver's residual
// flow. Stored under `key` as absolute flow t → t+1 for all N points of frame t, [N, 3] float32,
// OpenSceneFlow's prediction convention: pose flow + the residual at the window's points, the pose
// flow alone elsewhere. The last frame (no next frame) gets zeros. Labels are cached by the label
// stage like any other (the key of the cache hashes the solver and its options), so the teacher
// runs once per train split.
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/api/window_needs.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/core/plugin_ref.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow::plugins {

struct TeacherFlowOptions {
  TEFLOW_ARG(PluginRef, solver) = PluginRef().name("icpflow");
  TEFLOW_ARG(std::string, key) = "teacher";
  TEFLOW_ARG(int64_t, seed) = 42069;

  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v, solver, "the teacher: a solver plugin {name, options} (e.g. nsfp, fastnsf, icpflow)");
    TEFLOW_FIELD(v, key, "label key of the stored flow (the pseudo_labels supervisor's `key`)");
    TEFLOW_FIELD(v, seed, "frame t's solve is seeded with seed + t");
  }
  void Validate(OptionsCheck& c) const {
    c.Require(!key_.empty(), "key", "\"\"", "a non-empty key");
    TEFLOW_REQUIRE(c,
                   key_ != "dufo" && key_ != "dufocluster" && key_ != "cluster",
                   key,
                   "a key other than the label keys dufo, dufocluster and cluster");
  }
};

class TeacherFlow final : public Segmenter {
 public:
  using Options = TeacherFlowOptions;
  explicit TeacherFlow(const Options& options)
      : options_(options),
        solver_(Registry::Global().Create<Solver>(
            options.solver().name(), options.solver().options(), "segmenter/teacher_flow: solver")),
        windows_(WindowsForSolver(solver_->Needs())) {}

  std::vector<std::string> Consumes() const override { return {}; }
  std::vector<std::string> Produces() const override { return {options_.key()}; }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    const int64_t n = scene.size();
    Frame frame = n > 0 ? scene.Read(0) : Frame();  // frame t; each frame is read here once
    for (int64_t t = 0; t < n; ++t) {
      torch::Tensor flow = torch::zeros({frame.size(), 3}, torch::kFloat32);
      Frame next;
      if (t + 1 < n) {
        next = scene.Read(t + 1);
        const Window window = BuildWindow(scene, t, windows_);
        torch::manual_seed(static_cast<uint64_t>(options_.seed() + t));
        const SolverResult r = solver_->Solve(window, {context.threads});
        flow = PoseFlow(frame.points, frame.pose, next.pose);
        flow.index_add_(0, window.point_index, r.flow.to(torch::kFloat32));
      }
      labels.frames[static_cast<std::size_t>(t)][options_.key()] = flow.contiguous();
      frame = std::move(next);
      if (context.progress) context.progress(t + 1, n);
    }
  }

 private:
  Options options_;
  std::shared_ptr<Solver> solver_;
  WindowOptions windows_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::TeacherFlow,
              teflow::Segmenter,
              "teacher_flow",
              "a solver's flow of every frame stored as a label (the teacher of ZeroFlow-style "
              "distillation)");
