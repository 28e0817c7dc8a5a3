// teflow/nn/kernel_isa.hpp — which instruction set the project's own CPU kernels (the fused sparse
// convolutions, teflow/nn/sparse_conv.hpp) run on. The build is portable (baseline x86-64); the
// AVX2 + FMA and AVX-512 (F + VL) variants are compiled beside the generic one and the best the
// CPU has is chosen at the first call. TEFLOW_KERNEL_ISA=generic|avx2|avx512 in the environment,
// or ForceKernelIsa, picks one (tests force each the machine has; benchmarks compare them).
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

enum class KernelIsa { kAuto, kGeneric, kAvx2, kAvx512 };

/// The variants this CPU can run, generic first, best last.
TEFLOW_API std::vector<KernelIsa> AvailableKernelIsas();
/// Uses `isa` from now on (kAuto: TEFLOW_KERNEL_ISA if set, else the best available). Throws
/// teflow::Error naming the CPU's variants when it cannot run `isa`.
TEFLOW_API void ForceKernelIsa(KernelIsa isa);
/// The variant in use.
TEFLOW_API KernelIsa ActiveKernelIsa();
/// "generic", "avx2", "avx512" ("auto" for kAuto).
TEFLOW_API std::string KernelIsaName(KernelIsa isa);
/// The variant named `name` (one of KernelIsaName's); teflow::Error listing the names otherwise.
TEFLOW_API KernelIsa KernelIsaNamed(const std::string& name);

}  // namespace teflow::sparse
