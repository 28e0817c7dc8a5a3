// teflow/geometry/knn.hpp — k nearest neighbours in 3-D.
//
// KdTree is an exact k-d tree over [M, 3] float32 points with two interchangeable back ends:
//   kCompact (default) — our 3-D midpoint tree (src/geometry/compact_kdtree.hpp), k ≤ 64, faster
//                        to build and query than FLANN on LiDAR clouds (bench/RESULTS.md);
//   kFlann             — FLANN's KDTreeSingleIndex with unlimited checks (any k), the cross-check.
// Queries are batched, put in Morton (Z-curve) order for cache locality, and handed out in blocks
// to `threads` worker threads (0 = all cores). Both back ends return the same neighbours; equal
// distances go to the lower index. BruteForceNearest is the exact reference (float64 distance
// matrix) for tests. Distances are SQUARED Euclidean, as the reference chamfer returns them.
#pragma once

#include <torch/types.h>

#include <memory>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API KnnResult {
  torch::Tensor dist2;  ///< [N, k] float32 squared distances, ascending
  torch::Tensor index;  ///< [N, k] int64 rows of the indexed points
};

enum class KnnBackend { kCompact, kFlann };

class TEFLOW_API KdTree {
 public:
  /// `points`: [M, 3] (copied to float32 CPU memory the tree keeps). M may be 0. `leaf_size` 0
  /// takes the back end's tuned default (24 compact, 32 FLANN); `threads` builds (compact only).
  explicit KdTree(const torch::Tensor& points,
                  KnnBackend backend = KnnBackend::kCompact,
                  int leaf_size = 0,
                  int threads = 0);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// k nearest indexed points of every query ([N, 3]). Throws ShapeError for bad shapes, k > M
  /// or (compact back end) k > 64.
  KnnResult Query(const torch::Tensor& queries,
                  int k = 1,
                  int threads = 0,
                  const torch::Tensor& query_order = torch::Tensor()) const;
  /// The nearest indexed point of every query among those within squared distance `max_dist2`
  /// (the search prunes everything farther from the start, so far queries are cheap): [N, 1]
  /// results, index -1 and dist2 +inf where no point is that close. Any back end (FLANN: an exact
  /// 1-NN, then the bound applied).
  KnnResult NearestWithin(const torch::Tensor& queries,
                          double max_dist2,
                          int threads = 0,
                          const torch::Tensor& query_order = torch::Tensor()) const;
  /// Rows of the indexed points in the tree's leaf order ([M] int64, spatially coherent; compact
  /// back end, undefined for FLANN). Searching the same cloud's points in another tree, pass it as
  /// `query_order` (above, and Query): the queries are then taken in that order instead of being
  /// sorted along a Morton curve first (any permutation of the query rows is accepted; the
  /// results are the same in every order).
  torch::Tensor LeafOrder() const;
  int64_t size() const;
  KnnBackend backend() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot: build a tree over `points` and query it.
TEFLOW_API KnnResult NearestNeighbors(const torch::Tensor& queries,
                                      const torch::Tensor& points,
                                      int k = 1,
                                      int threads = 0,
                                      KnnBackend backend = KnnBackend::kCompact);

/// Exact brute force (float64 accumulation), ties to the lower index.
TEFLOW_API KnnResult BruteForceNearest(const torch::Tensor& queries,
                                       const torch::Tensor& points,
                                       int k = 1);

}  // namespace teflow
