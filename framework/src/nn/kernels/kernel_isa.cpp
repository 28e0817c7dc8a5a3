// Run-time choice of the fused kernels' instruction set (teflow/nn/kernel_isa.hpp): the CPU's
// features from GCC's __builtin_cpu_supports (cpuid and the OS's saved vector state), the
// TEFLOW_KERNEL_ISA override, and ForceKernelIsa.
#include "teflow/nn/kernel_isa.hpp"

#include <atomic>
#include <cstdlib>

#include "fused_conv_kernels.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"

namespace teflow::sparse {

TEFLOW_ENUM_NAMES(KernelIsa,
                  {KernelIsa::kAuto, "auto"},
                  {KernelIsa::kGeneric, "generic"},
                  {KernelIsa::kAvx2, "avx2"},
                  {KernelIsa::kAvx512, "avx512"})

namespace {

bool CpuHas(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::kGeneric:
      return true;
    case KernelIsa::kAvx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelIsa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelIsa::kAuto:
      return true;
  }
  return false;
}

std::string AvailableText() {
  std::string text;
  for (KernelIsa isa : AvailableKernelIsas())
    text += (text.empty() ? "" : ", ") + KernelIsaName(isa);
  return text;
}

KernelIsa Resolve(KernelIsa isa) {
  if (isa == KernelIsa::kAuto) {
    if (const char* env = std::getenv("TEFLOW_KERNEL_ISA"); env != nullptr && *env != '\0') {
      try {
        isa = KernelIsaNamed(env);
      } catch (const Error& e) {
        throw Error(std::string("TEFLOW_KERNEL_ISA: ") + e.what());
      }
      if (isa != KernelIsa::kAuto && !CpuHas(isa)) {
        throw Error("TEFLOW_KERNEL_ISA=" + std::string(env) + ": this CPU runs only " +
                    AvailableText());
      }
    }
    if (isa == KernelIsa::kAuto) isa = AvailableKernelIsas().back();
  }
  if (!CpuHas(isa)) {
    throw Error("kernel variant " + KernelIsaName(isa) + " cannot run on this CPU, which runs " +
                AvailableText());
  }
  return isa;
}

// -1: not chosen yet.
std::atomic<int> g_active{-1};

}  // namespace

std::vector<KernelIsa> AvailableKernelIsas() {
  std::vector<KernelIsa> isas;
  for (KernelIsa isa : {KernelIsa::kGeneric, KernelIsa::kAvx2, KernelIsa::kAvx512})
    if (CpuHas(isa)) isas.push_back(isa);
  return isas;
}

void ForceKernelIsa(KernelIsa isa) { g_active.store(static_cast<int>(Resolve(isa))); }

KernelIsa ActiveKernelIsa() {
  int active = g_active.load(std::memory_order_relaxed);
  if (active < 0) {
    active = static_cast<int>(Resolve(KernelIsa::kAuto));
    g_active.store(active);
  }
  return static_cast<KernelIsa>(active);
}

std::string KernelIsaName(KernelIsa isa) { return EnumName(isa); }

KernelIsa KernelIsaNamed(const std::string& name) {
  for (const auto& [isa, text] : TeflowEnumNames(static_cast<const KernelIsa*>(nullptr)))
    if (name == text) return isa;
  throw Error("'" + name + "' is not a kernel variant; use one of: auto, generic, avx2, avx512");
}

namespace kernels {

KernelSet ActiveFloatKernels() {
  switch (ActiveKernelIsa()) {
    case KernelIsa::kAvx512:
      return Avx512Kernels();
    case KernelIsa::kAvx2:
      return Avx2Kernels();
    default:
      return GenericKernelsFloat();
  }
}

}  // namespace kernels
}  // namespace teflow::sparse
