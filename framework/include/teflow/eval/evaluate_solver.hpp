// teflow/eval/evaluate_solver.hpp — an optimisation baseline (teflow/api/solver.hpp) over the
// evaluation frames: the same loop, metrics, images and prediction files as a trained backbone
// (EvaluateFlow), with every Solve() timed. Before the window of frames[k] the torch generator is
// seeded with seed + k, so a solver's random initialisation is reproducible frame by frame, and
// the same whichever rank of a data-parallel job (`group`, see EvaluateFlow) solves the frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/api/solver.hpp"
#include "teflow/api/window_needs.hpp"  // WindowsForSolver
#include "teflow/core/export.hpp"
#include "teflow/eval/evaluate_backbone.hpp"

namespace teflow {

/// `solver` over `request`'s frames; the window of frames[k] is solved after
/// torch::manual_seed(seed + k), with `context`'s threads.
TEFLOW_API EvalReport EvaluateSolver(Solver& solver,
                                     const SolverContext& context,
                                     uint64_t seed,
                                     const EvalRequest& request);

}  // namespace teflow
