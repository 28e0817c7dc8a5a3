// teflow/eval/stored_predictions.hpp — score predictions stored in a folder of OpenSceneFlow .h5
// scenes (`teflow eval`), whichever codebase wrote them: the dataset `prediction` of each frame
// group holds absolute flow [N, 3] float32 for all N points (OpenSceneFlow's save.py convention).
//
// Frames evaluated, in this order of preference:
//   1. the entries of `index` (an index_eval.pkl-style file), when given;
//   2. <folder>/index_eval.pkl, when it exists;
//   3. every frame that has ground-truth flow and a next frame.
// An index entry that is the last frame of its scene has no next pose: it is skipped and counted
// in the report's notes (OpenSceneFlow's loader substitutes the previous entry instead).
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/eval/evaluator.hpp"

namespace teflow {

struct TEFLOW_API StoredEvalRequest {
  std::string folder;
  std::string prediction;  ///< h5 dataset name; "flow" scores the ground truth itself
  std::string index;       ///< optional index file (see above)
  /// At least one (the tools default to teflow/run/tool_defaults.hpp's eval.metrics).
  std::vector<MetricRequest> metrics;
};

/// Shows a progress bar with ETA on stderr. Throws DataError naming the folder, scene file, frame
/// group or dataset that is missing or malformed (a missing prediction lists the frame's [N, 3]
/// datasets that could be meant).
TEFLOW_API EvalReport EvaluateStoredPredictions(const StoredEvalRequest& request);

/// Parses "threeway_epe,bucketed_epe" into requests with default options. Throws ConfigError for
/// an empty list or an empty name.
TEFLOW_API std::vector<MetricRequest> ParseMetricList(const std::string& list);

}  // namespace teflow
