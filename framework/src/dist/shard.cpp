#include "teflow/dist/shard.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include "teflow/dist/launch_environment.hpp"

namespace teflow {

int64_t ShardedStepsPerEpoch(std::size_t samples, int64_t local_batch, int world_size) {
  if (local_batch < 1 || world_size < 1) {
    throw DistributedError("ShardedStepsPerEpoch: batch " + std::to_string(local_batch) +
                           ", world size " + std::to_string(world_size) + " (both must be >= 1)");
  }
  const int64_t global = local_batch * world_size;
  return (static_cast<int64_t>(samples) + global - 1) / global;
}

std::vector<std::size_t> RankBatch(const std::vector<std::size_t>& order,
                                   int64_t step,
                                   int64_t local_batch,
                                   int rank,
                                   int world_size) {
  const int64_t steps = ShardedStepsPerEpoch(order.size(), local_batch, world_size);
  if (rank < 0 || rank >= world_size || step < 0 || step >= steps) {
    throw DistributedError("RankBatch: step " + std::to_string(step) + " of " +
                           std::to_string(steps) + ", rank " + std::to_string(rank) + " of " +
                           std::to_string(world_size));
  }
  const int64_t n = static_cast<int64_t>(order.size());
  std::vector<std::size_t> out;
  const int64_t begin = step * local_batch * world_size + rank * local_batch;
  if (world_size == 1) {  // a single process: the plain batch, the last one possibly short
    for (int64_t i = begin; i < std::min(begin + local_batch, n); ++i)
      out.push_back(order[static_cast<std::size_t>(i)]);
    return out;
  }
  for (int64_t i = begin; i < begin + local_batch; ++i)
    out.push_back(order[static_cast<std::size_t>(i % n)]);
  return out;
}

std::vector<int> ShareByCost(const std::vector<int64_t>& costs, int world_size) {
  if (world_size < 1)
    throw DistributedError("ShareByCost: world size " + std::to_string(world_size) +
                           " (must be >= 1)");
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i : order) {
    if (costs[i] < 0)
      throw DistributedError("ShareByCost: job " + std::to_string(i) + " has cost " +
                             std::to_string(costs[i]));
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return costs[a] > costs[b];
  });
  std::vector<int64_t> load(static_cast<std::size_t>(world_size), 0);
  std::vector<int> owner(costs.size(), 0);
  for (std::size_t i : order) {
    const auto least =
        std::min_element(load.begin(), load.end());  // the first of equal loads: the lower rank
    owner[i] = static_cast<int>(least - load.begin());
    *least += costs[i];
  }
  return owner;
}

}  // namespace teflow
