// teflow/nn/rulebook.hpp — the (input row, output row) pairs of a sparse convolution, per kernel
// offset, with exactly spconv 2.3.6's semantics (reference/networks-losses-training.md §1.4):
//
//   cross-correlation: output site o reads input site i = o·stride − pad + r for kernel offset r;
//   submanifold (odd kernel k, stride 1, pad k//2): output set = input set, same row order,
//     out[o] = Σ_r W_r · x[o + r − k//2] over the active neighbours;
//   strided (kernel = stride s per axis, pad 0): output extent floor(D / s); input i feeds the one
//     output o = floor(i / s) with offset r = i − s·o, dropped when o ≥ floor(D / s) (the last
//     slice of an odd extent); output set = the distinct coarse sites;
//   inverse of a strided convolution: the same pairs reversed, output set = its input set, and
//     sites whose coarse parent was dropped get no pair (a zero output, there is no bias).
//
// Kernel offsets are flattened row-major over the axes: r = (r_x·k_y + r_y)·k_z + r_z (the centre
// of 3×3×3 is 13); the weight of a convolution is [K, C_in, C_out] in that order. Within one
// offset every input row and every output row appears at most once, so the scatter of one
// offset has no write conflicts. Pairs of an offset are in ascending output row (submanifold) or
// input row (strided) order.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

/// Kernel extents per spatial axis (e.g. {3, 3, 3}, {3, 3, 3, 1}); pass it as Kernel{...} to a
/// module holder, whose forwarding constructor cannot take a bare brace list.
using Kernel = std::vector<int64_t>;

/// The fused CPU convolution's views of a rulebook's pairs (private to sparse_conv.cpp).
struct FusedPlans;

struct TEFLOW_API Rulebook {
  std::vector<int64_t> kernel;  ///< extent per spatial axis
  torch::Tensor in_index;       ///< [P] int64 (CPU) input row of every pair, grouped by offset
  torch::Tensor out_index;      ///< [P] int64 (CPU) output row of every pair
  std::vector<int64_t>
      offset_start;  ///< [K + 1]: pairs of offset r are [offset_start[r], offset_start[r+1])
  int64_t num_in = 0;
  int64_t num_out = 0;
  /// Offset whose pairs are (i, i) for every row (the submanifold centre), or −1. The convolution
  /// uses a plain matrix product for it.
  int64_t identity_offset = -1;
  /// Offset K−1−r holds exactly the pairs of offset r with input and output swapped (true for a
  /// submanifold rulebook): the transposed product runs on the same pairs, offsets mirrored.
  bool mirror_symmetric = false;
  /// Built by the fused CPU convolution on first use and kept with the rulebook.
  mutable std::shared_ptr<FusedPlans> fused;

  int64_t offsets() const { return static_cast<int64_t>(offset_start.size()) - 1; }
  int64_t pairs() const { return offset_start.empty() ? 0 : offset_start.back(); }
  /// Pairs (out, in) swapped: the rulebook of the inverse convolution (its own fused plans).
  Rulebook Transposed() const;
};

/// coords [N, 1 + D] int32 (batch, spatial...), rows unique, in range of `shape`; `kernel` odd.
TEFLOW_API Rulebook SubmanifoldRulebook(const torch::Tensor& coords,
                                        const std::vector<int64_t>& shape,
                                        const std::vector<int64_t>& kernel);

/// Coarse sites and pairs of a strided convolution with kernel = stride = `kernel` per axis.
/// Returns the coarse coords [M, 1 + D] int32 (first-appearance order) through `coarse_coords`.
TEFLOW_API Rulebook StridedRulebook(const torch::Tensor& coords,
                                    const std::vector<int64_t>& shape,
                                    const std::vector<int64_t>& kernel,
                                    torch::Tensor& coarse_coords);

/// Output extents of a strided convolution: floor(shape[d] / kernel[d]).
TEFLOW_API std::vector<int64_t> StridedShape(const std::vector<int64_t>& shape,
                                             const std::vector<int64_t>& kernel);

}  // namespace teflow::sparse
