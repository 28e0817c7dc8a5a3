// teflow/nn/conv_profile.hpp — where the time of the sparse convolutions goes, for benchmarks
// and `teflow` diagnostics: wall seconds spent building rulebooks and plans, in the fused CPU
// kernels, and in the gather–GEMM–scatter path's steps (forward and backward), and the useful
// multiply–adds done. Off by default;
// when off the cost is one relaxed atomic load per step.
#pragma once

#include <cstdint>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

struct TEFLOW_API ConvProfile {
  double rulebook_s = 0;  ///< building rulebooks (submanifold and strided) and the fused plans
  double fused_s = 0;     ///< the fused CPU kernels (gather, multiply and accumulate in one)
  double gather_s = 0;    ///< kCpuGemm: copying input rows into the per-offset buffers
  double gemm_s = 0;      ///< kCpuGemm: matrix products (including the submanifold centre)
  double scatter_s = 0;   ///< kCpuGemm: adding product rows into the outputs
  int64_t macs = 0;       ///< useful multiply–adds (pairs × C_in × C_out, forward and backward)
  /// Seconds of all parts.
  double total_s() const;
  /// Useful GFLOP/s (2 · macs) over the product time (everything but rulebooks and plans).
  double gflops() const;
  /// One line: seconds per part and the useful GFLOP/s.
  std::string ToText() const;
};

TEFLOW_API void EnableConvProfile(bool on);
TEFLOW_API bool ConvProfileEnabled();
/// The totals since the last reset (thread-safe snapshot).
TEFLOW_API ConvProfile ConvProfileTotals();
TEFLOW_API void ResetConvProfile();

}  // namespace teflow::sparse
