// teflow/api/window_needs.hpp — what the plugins' Needs() make of the windows they are given: the
// one place where a backbone's, a supervisor's or a solver's frames, grid and ground-truth needs
// become WindowOptions (teflow/data/window_builder.hpp). The trainer, the evaluator, `teflow
// predict`, `teflow supervise`, the target stage and teacher_flow all call these.
#pragma once

#include <string>

#include "teflow/api/backbone.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/api/supervisor.hpp"
#include "teflow/core/export.hpp"
#include "teflow/data/window_builder.hpp"

namespace teflow {

/// The window options a backbone and a supervisor need together: history = the deepest past frame
/// either asks for; range = the backbone's (its grid); ground truth only when the supervisor asks
/// for it (CreateSupervisor has checked that it may); the stored flow when it asks for one.
TEFLOW_API WindowOptions WindowsFor(const BackboneNeeds& backbone,
                                    const SupervisorNeeds& supervisor);

/// Throws ConfigError unless `backbone` (`backbone_name`, e.g. "backbone/deflow") produces every
/// extra output `supervisor` reads (SupervisorNeeds::extra_outputs), naming the missing ones, what
/// the backbone produces and `context` (e.g. "variant semanticflow") first.
TEFLOW_API void RequireExtraOutputs(const Backbone& backbone,
                                    const std::string& backbone_name,
                                    const SupervisorNeeds& supervisor,
                                    const std::string& context = "");

/// The window options a solver needs: history = its deepest past frame, its range (empty = no
/// crop), no labels, no ground truth. ConfigError when its frames lack +1.
TEFLOW_API WindowOptions WindowsForSolver(const SolverNeeds& needs);

}  // namespace teflow
