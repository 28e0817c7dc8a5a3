// teflow/cluster/agreement.hpp — comparing two clusterings of the same points.
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

/// Adjusted Rand index (Hubert & Arabie 1985) of two labelings [N] (any integer dtype), as
/// sklearn.metrics.adjusted_rand_score computes it: noise (−1) is one label like any other.
/// 1 for identical partitions (also when both are a single group), about 0 for independent ones.
TEFLOW_API double AdjustedRandIndex(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace teflow
