// teflow/src/eval/eval_round.hpp (internal) — one round of a data-parallel evaluation: each of
// the `world` ranks predicted at most one frame (rank r frame begin + r); every rank learns every
// rank's prediction and model timing. The predictions are summed into one buffer in which each
// rank's rows are written by that rank alone (zeros elsewhere), so the exchange is exact and the
// metrics are those of one process given the same predictions.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace teflow {

class ProcessGroup;

/// What this rank brings to the round.
struct RoundEntry {
  bool has_frame = false;    ///< the rank had a frame this round
  torch::Tensor prediction;  ///< [N, 3] float32, undefined when the frame has no ground truth
  double seconds = 0.0;      ///< the model call's wall time
  int64_t iterations = -1;   ///< the solver's iterations (-1: not counted)
};

/// What every rank learns of the round, per rank r.
struct RoundShare {
  std::vector<int64_t> rows;        ///< rows of r's prediction; -1 when r predicted nothing
  std::vector<double> seconds;      ///< r's model seconds
  std::vector<int64_t> iterations;  ///< r's iterations
  std::vector<int64_t> offset;      ///< r's first row in `all` (size world + 1)
  torch::Tensor all;                ///< [sum rows, 3] float32: every prediction of the round

  bool Predicted(int r) const { return rows[static_cast<std::size_t>(r)] >= 0; }
  /// r's prediction (undefined when r predicted nothing).
  torch::Tensor PredictionOf(int r) const;
};

/// Collective: every rank of `group` calls it once per round.
RoundShare ShareRound(ProcessGroup& group, const RoundEntry& mine);

}  // namespace teflow
