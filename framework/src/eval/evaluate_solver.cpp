#include "teflow/eval/evaluate_solver.hpp"

#include <torch/torch.h>

#include <map>
#include <string>
#include <utility>

#include "teflow/core/error.hpp"

namespace teflow {

EvalReport EvaluateSolver(Solver& solver,
                          const SolverContext& context,
                          uint64_t seed,
                          const EvalRequest& request) {
  const std::vector<EvalFrame>& frames = request.frames;
  std::map<std::pair<std::string, int64_t>, uint64_t>
      position;  // (scene, t) -> k, its place in `frames`
  for (std::size_t k = 0; k < frames.size(); ++k)
    position.emplace(std::make_pair(frames[k].scene->name(), frames[k].t), k);
  const ResidualFlowFn solve = [&](const Window& w, int64_t& iterations) {
    torch::manual_seed(seed + position.at({w.scene, w.frame_index}));
    SolverResult result = solver.Solve(w, context);
    if (!result.flow.defined()) {
      throw ShapeError("solver " + request.label + ": " + w.scene + " frame " +
                       std::to_string(w.frame_index) + ": Solve() returned no flow");
    }
    iterations = result.iterations;
    return result.flow.detach();
  };
  return EvaluateFlow(solve, request);
}

}  // namespace teflow
