// compact_kdtree.hpp (private) — an exact 3-D k-d tree tuned for the small-k queries of the
// self-supervised losses (k = 1 two-way nearest neighbour on ~100k-point LiDAR clouds).
//
// Layout: points are copied in tree order (contiguous xyz float32 per leaf, so a leaf scan touches
// one run of cache lines). Build: each node splits its points at the MIDPOINT of the widest side
// of their bounding box (a "midpoint" tree: fat cells, which suit LiDAR clouds whose density falls
// with range far better than median splits do), and keeps the gap between the two halves (largest
// left coordinate, smallest right coordinate); leaves hold at most `leaf_size` points, or any
// number of identical points. Below the top levels, subtrees are built by a pool of threads.
// Search: depth-first, nearer child first, the farther child visited only if its half-space is
// within the current k-th distance (incremental per-dimension offsets, Arya & Mount), no heap
// allocation per query. Distances are squared, computed in float32.
// Equal distances resolve to the lower original index, as BruteForceNearest does.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <vector>

namespace teflow::detail {

class CompactKdTree {
 public:
  static constexpr int kMaxK = 64;

  /// `xyz`: m rows of 3 float32 (copied). m may be 0.
  CompactKdTree(const float* xyz, int64_t m, int leaf_size, int threads);

  /// The k (1 ≤ k ≤ min(kMaxK, size())) nearest points of `query` (3 floats): squared distances
  /// ascending in dist2[0..k), original row indices in index[0..k).
  void Query(const float* query, int k, float* dist2, int64_t* index) const;
  /// k = 1, the hot path. (Seeding it with the previous query's answer was measured: no gain.)
  /// Only points within squared distance `bound2` are considered (the search prunes everything
  /// farther from the start); none there: index = -1, dist2 = +inf.
  void Nearest(const float* query,
               float* dist2,
               int64_t* index,
               float bound2 = std::numeric_limits<float>::infinity()) const;

  int64_t size() const { return static_cast<int64_t>(original_.size()); }
  /// Input rows in the tree's leaf order (tree row -> input row).
  const std::vector<int64_t>& leaf_order() const { return original_; }

 private:
  // Inner node: children at `child` and `child + 1` (allocated as a pair). Leaf: dim = -1 and
  // point rows [begin, end).
  struct Node {
    float left_max = 0.0f;   ///< inner: largest coordinate along dim in the left child
    float right_min = 0.0f;  ///< inner: smallest coordinate along dim in the right child
    int32_t dim = -1;
    int32_t child = 0;  ///< inner: left child; leaf: first point row
    int32_t end = 0;    ///< leaf: one past the last point row
  };
  struct Row {
    float p[3];
    int64_t original;
  };

  struct Subtree {
    int32_t node;
    int64_t begin, end;
  };
  /// Builds node `node` over rows [begin, end); with `deferred`, subtrees of at most `defer_below`
  /// rows are listed there instead of built.
  void Build(std::vector<Row>& rows,
             int32_t node,
             int64_t begin,
             int64_t end,
             int64_t defer_below,
             std::vector<Subtree>* deferred);

  template <class Best>
  void Search(int32_t node, const float* q, float mindist, float* offset, Best& best) const;

  std::vector<float> xyz_;         ///< [m, 3] in tree order
  std::vector<int64_t> original_;  ///< tree row -> input row
  std::vector<Node> nodes_;
  std::atomic<int32_t> used_nodes_{0};
  int leaf_size_;
};

}  // namespace teflow::detail
