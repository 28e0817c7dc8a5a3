// teflow/losses/batch_reduction.hpp — how a supervisor combines the per-window values of a batch:
// summed (OpenSceneFlow's losses add the windows of a batch) or averaged. Shared by the supervised
// losses (deflow, pseudo_labels) as the option `batch_reduction: sum | mean`.
#pragma once

#include "teflow/core/options.hpp"

namespace teflow {

enum class BatchReduction { kSum, kMean };
TEFLOW_ENUM_NAMES(BatchReduction, {BatchReduction::kSum, "sum"}, {BatchReduction::kMean, "mean"})

}  // namespace teflow
