#include "compact_kdtree.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "teflow/core/parallel.hpp"

namespace teflow::detail {
namespace {

inline float Dist2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// (dist, index) lexicographic order: the brute-force tie rule.
inline bool Better(float d, int64_t i, float best_d, int64_t best_i) {
  return d < best_d || (d == best_d && i < best_i);
}

struct BestOne {
  float dist = std::numeric_limits<float>::infinity();
  int64_t index = std::numeric_limits<int64_t>::max();
  float worst() const { return dist; }
  void Offer(float d, int64_t i) {
    if (Better(d, i, dist, index)) {
      dist = d;
      index = i;
    }
  }
};

struct BestK {
  int k;
  float dist[CompactKdTree::kMaxK];
  int64_t index[CompactKdTree::kMaxK];
  explicit BestK(int k_) : k(k_) {
    std::fill(dist, dist + k, std::numeric_limits<float>::infinity());
    std::fill(index, index + k, std::numeric_limits<int64_t>::max());
  }
  float worst() const { return dist[k - 1]; }
  void Offer(float d, int64_t i) {
    if (!Better(d, i, dist[k - 1], index[k - 1])) return;
    int j = k - 1;
    for (; j > 0 && Better(d, i, dist[j - 1], index[j - 1]); --j) {
      dist[j] = dist[j - 1];
      index[j] = index[j - 1];
    }
    dist[j] = d;
    index[j] = i;
  }
};

}  // namespace

CompactKdTree::CompactKdTree(const float* xyz, int64_t m, int leaf_size, int threads)
    : leaf_size_(std::max(1, leaf_size)) {
  if (m <= 0) return;
  std::vector<Row> rows(static_cast<std::size_t>(m));
  for (int64_t i = 0; i < m; ++i) rows[i] = Row{{xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]}, i};
  nodes_.resize(static_cast<std::size_t>(2 * m));  // every leaf holds >= 1 point: < 2m nodes
  used_nodes_ = 1;
  // Midpoint splits are unbalanced near the root of a LiDAR cloud (a few far points stretch the
  // box), so threads do not take fixed halves: the top of the tree is built serially down to
  // subtrees of at most m / (4 · threads) points, which the threads then take from a shared list.
  std::vector<Subtree> deferred;
  const int64_t defer_below = threads > 1 && m > 16384 ? m / (4 * threads) : 0;
  Build(rows, 0, 0, m, defer_below, &deferred);
  ParallelBlocks(
      static_cast<int64_t>(deferred.size()), threads, 1, [&](int, int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; ++i) {
          const Subtree& t = deferred[static_cast<std::size_t>(i)];
          Build(rows, t.node, t.begin, t.end, 0, nullptr);
        }
      });
  nodes_.resize(static_cast<std::size_t>(used_nodes_.load()));
  xyz_.resize(static_cast<std::size_t>(m) * 3);
  original_.resize(static_cast<std::size_t>(m));
  for (int64_t i = 0; i < m; ++i) {
    std::copy(rows[i].p, rows[i].p + 3, xyz_.begin() + i * 3);
    original_[i] = rows[i].original;
  }
}

void CompactKdTree::Build(std::vector<Row>& rows,
                          int32_t node,
                          int64_t begin,
                          int64_t end,
                          int64_t defer_below,
                          std::vector<Subtree>* deferred) {
  if (deferred != nullptr && end - begin <= defer_below) {
    deferred->push_back({node, begin, end});
    return;
  }
  float lo[3], hi[3];
  for (int d = 0; d < 3; ++d) lo[d] = hi[d] = rows[begin].p[d];
  for (int64_t i = begin + 1; i < end; ++i) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], rows[i].p[d]);
      hi[d] = std::max(hi[d], rows[i].p[d]);
    }
  }
  int dim = 0;
  for (int d = 1; d < 3; ++d)
    if (hi[d] - lo[d] > hi[dim] - lo[dim]) dim = d;
  Node& out = nodes_[node];
  const float mid = lo[dim] + 0.5f * (hi[dim] - lo[dim]);
  if (end - begin <= leaf_size_ || !(mid > lo[dim] && mid <= hi[dim])) {  // small, or all identical
    out.dim = -1;
    out.child = static_cast<int32_t>(begin);
    out.end = static_cast<int32_t>(end);
    return;
  }
  // Rows < mid go left; both sides are non-empty (the minimum is < mid <= the maximum).
  const int64_t split =
      std::partition(
          rows.begin() + begin, rows.begin() + end, [&](const Row& r) { return r.p[dim] < mid; }) -
      rows.begin();
  float left_max = lo[dim], right_min = hi[dim];
  for (int64_t i = begin; i < split; ++i) left_max = std::max(left_max, rows[i].p[dim]);
  for (int64_t i = split; i < end; ++i) right_min = std::min(right_min, rows[i].p[dim]);
  const int32_t child = used_nodes_.fetch_add(2);
  out.dim = dim;
  out.left_max = left_max;
  out.right_min = right_min;
  out.child = child;
  Build(rows, child, begin, split, defer_below, deferred);
  Build(rows, child + 1, split, end, defer_below, deferred);
}

template <class Best>
void CompactKdTree::Search(
    int32_t node, const float* q, float mindist, float* offset, Best& best) const {
  const Node& n = nodes_[node];
  if (n.dim < 0) {
    const float* p = xyz_.data() + static_cast<std::size_t>(n.child) * 3;
    for (int32_t i = n.child; i < n.end; ++i, p += 3) {
      const float d = Dist2(q, p);
      if (d <= best.worst()) best.Offer(d, original_[i]);  // most points fail here: no index load
    }
    return;
  }
  const float v = q[n.dim];
  const float to_left = v - n.left_max, to_right = v - n.right_min;
  const bool left_first = to_left + to_right < 0;  // nearer the left half's edge than the right's
  // The far half is at least |cut| away along dim; its offset replaces this dimension's.
  const float cut = left_first ? to_right : to_left;
  Search(left_first ? n.child : n.child + 1, q, mindist, offset, best);
  const float old = offset[n.dim];
  const float far_mindist = mindist - old * old + cut * cut;
  if (far_mindist <= best.worst()) {
    offset[n.dim] = cut;
    Search(left_first ? n.child + 1 : n.child, q, far_mindist, offset, best);
    offset[n.dim] = old;
  }
}

void CompactKdTree::Nearest(const float* query, float* dist2, int64_t* index, float bound2) const {
  BestOne best;
  best.dist = bound2;  // with index = max, a point at exactly bound2 is still taken
  float offset[3] = {0.0f, 0.0f, 0.0f};
  if (!nodes_.empty() && size() > 0) Search(0, query, 0.0f, offset, best);
  const bool found = best.index != std::numeric_limits<int64_t>::max();
  *dist2 = found ? best.dist : std::numeric_limits<float>::infinity();
  *index = found ? best.index : -1;
}

void CompactKdTree::Query(const float* query, int k, float* dist2, int64_t* index) const {
  if (k == 1) return Nearest(query, dist2, index);
  BestK best(k);
  float offset[3] = {0.0f, 0.0f, 0.0f};
  Search(0, query, 0.0f, offset, best);
  std::copy(best.dist, best.dist + k, dist2);
  std::copy(best.index, best.index + k, index);
}

}  // namespace teflow::detail
