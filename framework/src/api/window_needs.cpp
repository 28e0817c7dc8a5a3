#include "teflow/api/window_needs.hpp"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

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

void RequireExtraOutputs(const Backbone& backbone,
                         const std::string& backbone_name,
                         const SupervisorNeeds& supervisor,
                         const std::string& context) {
  const std::vector<std::string> produced = backbone.ExtraOutputNames();
  std::string missing, have;
  for (const std::string& name : supervisor.extra_outputs) {
    if (std::find(produced.begin(), produced.end(), name) == produced.end())
      missing += (missing.empty() ? "'" : ", '") + name + "'";
  }
  if (missing.empty()) return;
  for (const std::string& name : produced) have += (have.empty() ? "'" : ", '") + name + "'";
  throw ConfigError((context.empty() ? std::string() : context + ": ") +
                    "the supervisor reads the backbone's extra output(s) " + missing + ", which " +
                    backbone_name + " does not produce (it produces " +
                    (have.empty() ? std::string("none") : have) +
                    "); choose a backbone that predicts them (e.g. backbone/semanticflow's "
                    "'instance_masks') or another supervisor");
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
