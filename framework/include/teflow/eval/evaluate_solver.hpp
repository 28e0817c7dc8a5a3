// teflow/eval/evaluate_solver.hpp — an optimisation baseline (teflow/api/solver.hpp) over the
// evaluation frames: the same loop, metrics, images and prediction files as a trained backbone
// (EvaluateFlow), with every Solve() timed. Before the k-th window (k = 0, 1, ... in frame order)
// the torch generator is seeded with seed + k, so a solver's random initialisation is reproducible
// frame by frame and independent of which frames were evaluated before it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/api/solver.hpp"
#include "teflow/core/export.hpp"
#include "teflow/eval/evaluate_backbone.hpp"

namespace teflow {

TEFLOW_API EvalReport EvaluateSolver(Solver& solver, const SolverContext& context, uint64_t seed,
                                     const std::vector<EvalFrame>& frames, const WindowOptions& window,
                                     const std::vector<MetricRequest>& metrics, const std::string& label,
                                     const EvalOutputs& outputs = {});

/// The window options a solver needs: history = its deepest past frame, `range` its
/// point_cloud_range option (empty = no crop), no labels, no ground truth.
TEFLOW_API WindowOptions WindowsForSolver(const SolverNeeds& needs, const std::vector<double>& range);

}  // namespace teflow
