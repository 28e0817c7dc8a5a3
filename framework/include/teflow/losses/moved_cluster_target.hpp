// teflow/losses/moved_cluster_target.hpp — SeFlow's two-frame cluster target (the reference's
// cluster_based_pc0pc1, reference/networks-losses-training.md §4.3): of a cluster's points, sorted
// by their squared nearest-neighbour distance to frame t+1 (without the predicted flow), largest
// first, the first whose neighbour is dynamic gives the target NN(p) − p for the whole cluster.
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

/// dist2 [|C|] squared NN distances, nn_dynamic [|C|] bool (the neighbour is a dynamic point),
/// displacement [|C|, 3] NN(p) − p. Returns the [3] target, or an undefined tensor when no
/// neighbour is dynamic. Ties in dist2 keep the cluster's point order.
TEFLOW_API torch::Tensor MovedClusterTarget(const torch::Tensor& dist2,
                                            const torch::Tensor& nn_dynamic,
                                            const torch::Tensor& displacement);

}  // namespace teflow
