// teflow/core/blas_threads.hpp — OpenBLAS's own thread count, set for a while.
//
// OpenBLAS (the BLAS under Debian's LibTorch) runs its GEMMs on its own pthreads, which spin for a
// while after each call. Where the work is the project's OpenMP loops and only a few small GEMMs
// (a backbone's training or evaluation: the fused sparse convolutions use no BLAS), that spinning
// thread takes the second core from LibTorch's OpenMP worker, so a backbone runs on one BLAS
// thread (bench/RESULTS.md, "The CPU step on both cores", has the measurement). The solvers
// (NSFP, FastNSF) are large GEMMs and keep OpenBLAS's threads. The functions are found at run time
// (dlsym); with another BLAS the scope does nothing.
#pragma once

#include "teflow/core/export.hpp"

namespace teflow {

/// OpenBLAS's current thread count, or 0 when the process's BLAS is not OpenBLAS.
TEFLOW_API int BlasThreads();

/// While alive, OpenBLAS runs on `threads` threads (at least 1); the count before is restored
/// after.
class TEFLOW_API ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

 private:
  int previous_;
};

}  // namespace teflow
