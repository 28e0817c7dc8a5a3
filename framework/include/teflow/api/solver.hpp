// teflow/api/solver.hpp — the Solver plugin interface (registry kind "solver", folder
// plugins/solvers/): an optimisation-based scene-flow method with no training stage. For each
// evaluated window it returns the residual (non-ego) flow of frame t's points, the way a backbone's
// Forward does, but fits its own model at test time (NSFP, FastNSF, ICP-Flow) or none at all
// (ego-motion flow).
//
// The framework builds the window (frame t ego-compensated into frame t+1's coordinates, ground
// removed, cropped to the solver's `point_cloud_range` option when it has one), times each Solve()
// call and scores flow + pose flow through the same evaluator as a backbone. A solver never sees
// the ground truth (the windows carry no gt_* field) nor the label chain's labels.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// What a solver needs in each window.
struct TEFLOW_API SolverNeeds {
  /// Frame offsets relative to t besides t itself: +1 always; −1 … −h where the solver reads
  /// history.
  std::vector<int> frames = {1};
  /// [x_min, y_min, z_min, x_max, y_max, z_max] crop of both frames in frame t+1, metres; empty =
  /// every point.
  std::vector<double> range;
  /// Frames {+1}, cropped to `range`.
  static SolverNeeds Cropped(std::vector<double> range);
};

struct TEFLOW_API SolverContext {
  int threads = 0;  ///< worker threads for searches (0 = all cores)
};

/// One window's answer.
struct TEFLOW_API SolverResult {
  torch::Tensor flow;  ///< [N, 3] float32 residual flow of window.points (CPU); 0 = pose flow alone
  int64_t iterations = 0;      ///< objective evaluations made (0 for a closed-form solver)
  std::vector<double> losses;  ///< the objective at each of them (empty for a closed-form solver)
};

class TEFLOW_API Solver {
 public:
  static constexpr const char* kKind = "solver";

  Solver() = default;
  virtual ~Solver();  // out of line in libteflow_core.so (key function)
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  virtual SolverNeeds Needs() const = 0;
  /// Residual flow of `window.points`. Throws ShapeError naming the window when a needed frame is
  /// missing. Deterministic for a fixed torch::manual_seed (the framework seeds per window).
  virtual SolverResult Solve(const Window& window, const SolverContext& context) = 0;
};

/// The pair a two-frame solver fits: P0 = window.points, P1 = frame t+1's points ([N, 3], [M, 3]
/// float32, contiguous, detached), and `result` set to the ego-motion answer (zero residual flow).
/// False when either is empty: then `result` is the answer. ShapeError naming `owner` without
/// frame t+1.
TEFLOW_API bool SolverPairInputs(const Window& window,
                                 const char* owner,
                                 torch::Tensor& p0,
                                 torch::Tensor& p1,
                                 SolverResult& result);

}  // namespace teflow
