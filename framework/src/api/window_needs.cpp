#include "teflow/api/window_needs.hpp"

#include <algorithm>
#include <cstdint>

#include "teflow/core/error.hpp"

namespace teflow {

WindowOptions WindowsFor(const BackboneNeeds& backbone, const SupervisorNeeds& supervisor) {
  int64_t history = 0;
  for (int o : backbone.frames) history = std::max<int64_t>(history, -o);
  for (int o : supervisor.frames) history = std::max<int64_t>(history, -o);
  WindowOptions w;
  w.history(history)
      .range(backbone.range)
      .with_ground_truth(supervisor.ground_truth)
      .stored_flow(supervisor.stored_flow);
  return w;
}

WindowOptions WindowsForSolver(const SolverNeeds& needs) {
  int64_t history = 0;
  bool next = false;
  for (int o : needs.frames) {
    history = std::max<int64_t>(history, -o);
    next = next || o == 1;
  }
  if (!next)
    throw ConfigError("solver: Needs().frames must contain +1 (the frame the flow points to)");
  WindowOptions w;
  w.history(history).range(needs.range);
  return EvaluationWindows(w);
}

}  // namespace teflow
