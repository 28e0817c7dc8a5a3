// morton_order.hpp (private) — the permutation that sorts 3-D points along a Morton (Z-order)
// curve of cubic cells, so that consecutive points are spatial neighbours. Used to order k-NN
// queries (a shuffled cloud otherwise jumps across the tree on every query).
#pragma once

#include <torch/types.h>

namespace teflow::detail {

/// points: [N, 3] float32 contiguous CPU. Returns [N] int64, a stable argsort of the cell codes
/// (cells of `cell` metres from the cloud's minimum corner; 14 bits per axis and a radix sort of
/// code-and-row words below 4.2M points, 21 bits per axis and a tensor sort above).
torch::Tensor MortonOrder(const torch::Tensor& points, float cell);

}  // namespace teflow::detail
