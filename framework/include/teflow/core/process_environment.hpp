// teflow/core/process_environment.hpp — the environment a compute process of teflow runs in, set
// before main() does anything (the programs call PrepareComputeEnvironment first):
//
//   OMP_WAIT_POLICY=ACTIVE with GOMP_SPINCOUNT=10000 (both only when OMP_WAIT_POLICY is unset)
//     — LibTorch's OpenMP workers spin for about ten thousand iterations after a parallel region,
//     then sleep. A training step is thousands of parallel regions back to back (the fused
//     convolutions, batch norms, tree searches), and a worker that sleeps after each one is woken
//     for the next, so PASSIVE (sleep at once) makes the `cpu` step slower (bench/RESULTS.md, "The
//     CPU step on both cores", measures the settings). GNU OpenMP's default spin (300,000) and
//     longer ones take the cores from OpenBLAS's threads in the solvers' large GEMMs; OpenBLAS runs
//     on one thread while a backbone trains or evaluates (teflow/core/blas_threads.hpp).
//   MALLOC_MMAP_THRESHOLD_=4294967296, MALLOC_TRIM_THRESHOLD_=4294967296 — glibc serves blocks
//     above 32 MiB with a fresh mmap and unmaps them on free, so every large tensor of every
//     iteration pays page faults on all of its pages again: NSFP at 90k points spent 80 % of its
//     time in the kernel (5.7 s per iteration; 1.3 s with these two), and a cpu DeltaFlow
//     inference took 107 ms instead of 77 (bench/RESULTS.md). Freed memory then stays in the
//     process for reuse: its resident size stays at its peak.
//
// glibc and libgomp read these once, when they load, so the program sets what is unset and
// re-executes itself. A variable the user set is left alone.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// The variables above that `getenv` reports unset (GOMP_SPINCOUNT only with OMP_WAIT_POLICY),
/// with teflow's values, in the order above.
TEFLOW_API std::vector<std::pair<std::string, std::string>> ComputeEnvironmentChanges(
    const std::function<const char*(const char*)>& getenv);

/// Call first in main(): sets ComputeEnvironmentChanges(std::getenv) and re-executes the program
/// with the same arguments when there was any (returns only when nothing was unset or the exec
/// failed, in which case the defaults apply and the program is only slower).
TEFLOW_API void PrepareComputeEnvironment(char** argv);

}  // namespace teflow
