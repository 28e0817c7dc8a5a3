// solver/ego_motion — the "Ego Motion Flow" row of the paper's tables: every point moves with the
// ego vehicle alone, so the residual flow is zero ([N, 3] float32 zeros for window.points). Its
// dynamic bucket-normalized EPE is 1.000 by construction (the normalisation divides by the
// bucket's mean speed), which makes it the floor every learned row is read against.
#include <torch/torch.h>

#include "teflow/api/solver.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace teflow::plugins {

struct EgoMotionOptions {
  template <class V>
  void Visit(V&) {}
  void Validate(OptionsCheck&) const {}
};

class EgoMotion final : public Solver {
 public:
  using Options = EgoMotionOptions;
  explicit EgoMotion(const Options&) {}

  SolverNeeds Needs() const override { return {}; }

  SolverResult Solve(const Window& window, const SolverContext&) override {
    RequireFrame(window, 1, "solver/ego_motion");  // the contract: a missing t+1 is named
    SolverResult result;
    result.flow = torch::zeros({window.points.size(0), 3}, torch::kFloat32);
    return result;
  }
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::EgoMotion,
    teflow::Solver,
    "ego_motion",
    "Ego-motion flow baseline: zero residual flow (every point moves with the ego vehicle)");
