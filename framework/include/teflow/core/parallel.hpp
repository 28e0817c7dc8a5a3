// teflow/core/parallel.hpp — worker threads for data-parallel loops that LibTorch does not run
// (tree searches, ray casting): how many, and blocks of work handed out dynamically on OpenMP's
// threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace teflow {

/// `requested` worker threads, or every core when `requested` <= 0 (at least 1).
/// (The core count is read once: std::thread::hardware_concurrency reads /sys on every call.)
inline int WorkerCount(int64_t requested) {
  static const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return requested > 0 ? static_cast<int>(requested) : cores;
}

/// Runs body(worker, begin, end) over [0, n) in blocks of `block` items handed out through an
/// atomic counter, on at most `workers` threads (the calling thread is worker 0; no more threads
/// than blocks). Dynamic hand-out because the cost per item is uneven (dense near-range LiDAR
/// rings, sparse far field), so fixed halves leave a thread idle.
///
/// The threads are OpenMP's, the pool LibTorch's own loops run on: a fresh std::thread per call
/// would cost its start-up on every search, and would compete for the cores with OpenMP workers
/// still spinning after LibTorch's last parallel region. Inside another parallel region (nested)
/// OpenMP gives one thread, so the call runs serially on the caller, with worker = 0. An exception
/// of the body is rethrown on the calling thread once every worker has stopped. Without OpenMP
/// (a build without -fopenmp) the workers are std::threads.
template <class Body>
void ParallelBlocks(int64_t n, int workers, int64_t block, Body body) {
  workers = static_cast<int>(std::min<int64_t>(std::max(1, workers), (n + block - 1) / block));
  if (workers <= 1) {
    if (n > 0) body(0, int64_t{0}, n);
    return;
  }
  std::atomic<int64_t> next{0};
  std::exception_ptr failure;
  std::atomic_flag failed = ATOMIC_FLAG_INIT;
  auto work = [&](int worker) {
    try {
      for (int64_t begin = next.fetch_add(block); begin < n; begin = next.fetch_add(block)) {
        body(worker, begin, std::min(n, begin + block));
      }
    } catch (...) {
      if (!failed.test_and_set()) failure = std::current_exception();
      next.store(n);  // the others stop after their current block
    }
  };
#ifdef _OPENMP
#pragma omp parallel num_threads(workers)
  work(omp_get_thread_num());
#else
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
#endif
  if (failure) std::rethrow_exception(failure);
}

}  // namespace teflow
