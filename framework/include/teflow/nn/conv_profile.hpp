// teflow/nn/conv_profile.hpp — where the time of the sparse convolutions goes, for benchmarks
// and `teflow` diagnostics: wall seconds spent building rulebooks and in the CPU kernel's gather,
// GEMM and scatter steps (forward and backward), and the useful multiply–adds done. Off by default;
// when off the cost is one relaxed atomic load per step.
#pragma once

#include <cstdint>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

struct TEFLOW_API ConvProfile {
  double rulebook_s = 0;  ///< building rulebooks (submanifold and strided)
  double gather_s = 0;    ///< copying input rows into the per-offset buffers
  double gemm_s = 0;      ///< matrix products (including the submanifold centre)
  double scatter_s = 0;   ///< adding product rows into the outputs
  int64_t macs = 0;       ///< useful multiply–adds (pairs × C_in × C_out, forward and backward)
  /// One line: seconds per part and GFLOP/s of the GEMM time.
  std::string ToText() const;
};

TEFLOW_API void EnableConvProfile(bool on);
TEFLOW_API bool ConvProfileEnabled();
/// The totals since the last reset (thread-safe snapshot).
TEFLOW_API ConvProfile ConvProfileTotals();
TEFLOW_API void ResetConvProfile();

}  // namespace teflow::sparse
