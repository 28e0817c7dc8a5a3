// teflow/core/openmp_wait.hpp — LibTorch's OpenMP workers must sleep, not spin, between parallel
// regions, because the GEMMs run on OpenBLAS's own threads: with GNU OpenMP's default (spin for a
// while after every region) the idle OpenMP workers take the cores from OpenBLAS right after each
// elementwise op, and a DeltaFlow training step on 2 cores ran about 1.7× slower (bench/RESULTS.md).
// The wait policy is read once when libgomp loads, before main(), so the programs set it and
// re-execute themselves. An OMP_WAIT_POLICY the user set is left alone.
#pragma once

#include "teflow/core/export.hpp"

namespace teflow {

/// Call first in main(): when OMP_WAIT_POLICY is unset, sets it to PASSIVE and re-executes the
/// program with the same arguments (returns only if it is already set or the exec failed).
TEFLOW_API void UsePassiveOpenMpWait(char** argv);

}  // namespace teflow
