// teflow/dist/shard.hpp — which samples each rank trains on in a step of a data-parallel job, and
// which scenes each rank labels or scores in a stage that is shared out once (ShareByCost).
//
// Every rank shuffles the epoch's samples with the same seed (the trainer's (seed, epoch) draw), so
// all hold the same `order`. Global step k of the epoch covers order[k·B, (k+1)·B), B = world ×
// local batch b; rank r takes its slice [k·B + r·b, k·B + (r+1)·b). One rank (world 1) therefore
// sees exactly the batches of a single-process run, and W ranks with batch b together see the
// batches of one process with batch W·b: with a loss that is a mean over windows, the averaged
// gradient is that run's gradient. The epoch has ceil(N / B) steps. With W > 1 the last step wraps
// around to the start of `order` where it runs past the end, so every rank has b samples in every
// step (PyTorch's DistributedSampler pads the same way); with W = 1 it is short, as in a
// single-process run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// Steps in an epoch of `samples` samples at a global batch of world × local_batch.
TEFLOW_API int64_t ShardedStepsPerEpoch(std::size_t samples, int64_t local_batch, int world_size);

/// The samples (entries of `order`) rank `rank` trains on in step `step` of the epoch.
TEFLOW_API std::vector<std::size_t> RankBatch(const std::vector<std::size_t>& order,
                                              int64_t step,
                                              int64_t local_batch,
                                              int rank,
                                              int world_size);

/// The rank that handles each of `costs.size()` jobs (a scene's frames, say): the costliest job
/// first (ties: the lower index), each to the rank with the least cost so far (ties: the lower
/// rank) — the longest-processing-time rule, whose largest load is at most 4/3 of the best
/// possible. Deterministic, so every rank computes the same owners without talking. Throws
/// DistributedError for world_size < 1 or a negative cost.
TEFLOW_API std::vector<int> ShareByCost(const std::vector<int64_t>& costs, int world_size);

}  // namespace teflow
