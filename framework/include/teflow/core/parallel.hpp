// teflow/core/parallel.hpp — worker threads for data-parallel loops that LibTorch does not run
// (tree searches, ray casting): how many, and blocks of work handed out dynamically.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace teflow {

/// `requested` worker threads, or every core when `requested` <= 0 (at least 1).
inline int WorkerCount(int64_t requested) {
  return requested > 0 ? static_cast<int>(requested)
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

/// Runs body(worker, begin, end) over [0, n) in blocks of `block` items handed out through an
/// atomic counter, on at most `workers` threads (the calling thread is worker 0; no more threads
/// than blocks). Dynamic hand-out because the cost per item is uneven (dense near-range LiDAR
/// rings, sparse far field), so fixed halves leave a thread idle.
template <class Body>
void ParallelBlocks(int64_t n, int workers, int64_t block, Body body) {
  workers = static_cast<int>(std::min<int64_t>(std::max(1, workers), (n + block - 1) / block));
  if (workers <= 1) {
    if (n > 0) body(0, int64_t{0}, n);
    return;
  }
  std::atomic<int64_t> next{0};
  auto work = [&](int worker) {
    for (int64_t begin = next.fetch_add(block); begin < n; begin = next.fetch_add(block)) {
      body(worker, begin, std::min(n, begin + block));
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
}

}  // namespace teflow
