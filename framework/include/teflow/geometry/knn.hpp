// teflow/geometry/knn.hpp — k nearest neighbours in 3-D.
//
// KdTree wraps a FLANN single k-d tree (exact search) over [M, 3] float32 points; queries are
// batched and split over `threads` worker threads (0 = all cores). BruteForceNearest is the exact
// reference (chunked distance matrix; ties go to the lower index) for tests and small inputs.
// Distances are SQUARED Euclidean, as the reference chamfer returns them.
#pragma once

#include <memory>

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API KnnResult {
  torch::Tensor dist2;  ///< [N, k] float32 squared distances, ascending
  torch::Tensor index;  ///< [N, k] int64 rows of the indexed points
};

class TEFLOW_API KdTree {
 public:
  /// `points`: [M, 3] float32 (copied to contiguous CPU memory the tree keeps). M may be 0.
  explicit KdTree(const torch::Tensor& points, int leaf_size = 32);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// k nearest indexed points of every query ([N, 3] float32). Throws ShapeError for bad shapes
  /// or k > M.
  KnnResult Query(const torch::Tensor& queries, int k = 1, int threads = 0) const;
  int64_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot: build a tree over `points` and query it.
TEFLOW_API KnnResult NearestNeighbors(const torch::Tensor& queries, const torch::Tensor& points, int k = 1,
                                      int threads = 0);

/// Exact brute force (float64 accumulation), ties to the lower index.
TEFLOW_API KnnResult BruteForceNearest(const torch::Tensor& queries, const torch::Tensor& points, int k = 1);

}  // namespace teflow
