// teflow/nn/sparse_tensor.hpp — a batch of sparse voxel grids: active sites and their features.
//
//   features      [N, C] float32/float64, on any device (the network's)
//   coords        [N, 1 + D] int32, on the CPU: batch index, then D spatial coordinates (x, y, z
//                 for 3-D; x, y, z, τ for Flow4D's 4-D), each in [0, spatial_shape[d])
//   spatial_shape D extents of the grid (e.g. 512, 512, 40)
//
// Rows are unique sites. Tensors derived from one input (every layer's output at one resolution)
// share the `cache` of rulebooks, so a rulebook is built once per level and kernel and reused by
// every layer of that level, in the encoder and the decoder (spconv's indice_key, automatic).
// Batch norm over active sites is torch::nn::BatchNorm1d on `features`.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/nn/rulebook.hpp"

namespace teflow::sparse {

class IndexCache;

struct TEFLOW_API SparseTensor {
  torch::Tensor features;
  torch::Tensor coords;
  std::vector<int64_t> spatial_shape;
  int64_t batch_size = 1;
  std::shared_ptr<IndexCache> cache;

  /// Checks shapes, dtypes and ranges (ShapeError naming the first bad row) and starts a cache.
  static SparseTensor Create(torch::Tensor features,
                             torch::Tensor coords,
                             std::vector<int64_t> spatial_shape,
                             int64_t batch_size);
  /// The same sites (and cache) with other features [N, C'].
  SparseTensor Replace(torch::Tensor new_features) const;
  int64_t rows() const { return coords.size(0); }
  int dims() const { return static_cast<int>(spatial_shape.size()); }
  /// Packed site keys [N] int64 (row-major over batch, then the spatial axes): unique per site.
  torch::Tensor Keys() const;
};

/// A coarse level made by a strided convolution: its sites and the pairs fine → coarse.
struct TEFLOW_API Downsampled {
  torch::Tensor coords;  ///< [M, 1 + D] int32 coarse sites, first-appearance order over fine rows
  std::vector<int64_t> spatial_shape;
  Rulebook rulebook;  ///< in = fine rows, out = coarse rows
};

/// The rulebooks of one network input, keyed by (sites of a level, kernel). Thread-safe.
class TEFLOW_API IndexCache {
 public:
  /// Submanifold rulebook of `x`'s sites for an odd `kernel` (built on first use).
  const Rulebook& Submanifold(const SparseTensor& x, const std::vector<int64_t>& kernel);
  /// The coarse level of `x` for a strided convolution with kernel = stride (built on first use).
  const Downsampled& Strided(const SparseTensor& x, const std::vector<int64_t>& kernel);
  /// The inverse of the strided convolution that took `fine` to `coarse`: in = coarse rows,
  /// out = fine rows. Throws ShapeError when `coarse` is not that convolution's output.
  const Rulebook& Inverse(const SparseTensor& coarse,
                          const SparseTensor& fine,
                          const std::vector<int64_t>& kernel);
  /// How many rulebooks were built (for tests of the reuse).
  int64_t builds() const;

  IndexCache();
  ~IndexCache();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teflow::sparse
