// mutual_reachability_mst.hpp (private) — the geometric half of HDBSCAN: core distances and the
// exact minimum spanning tree of the mutual-reachability graph, over a float64 k-d tree.
//
// The tree: balanced median splits on the widest side, leaves of at most 16 points, a tight
// bounding box per node. Core distances: k + 1 nearest neighbours (the point itself included).
// MST: Borůvka. Each round, every point whose previous answer is no longer eligible (now in its own
// component) searches for its nearest point in ANOTHER component under
//   mrd(a, b) = max(core(a), core(b), ‖a − b‖ / alpha),
// pruning a node when max(core(a), min core in the node, box distance / alpha) cannot beat the best
// so far, or when all its points are in a's component; each component then adds its lightest edge
// (union-find drops an edge that would close a cycle, which only happens between equal weights).
// Each round at least halves the number of components. The result is an exact MST; where weights
// tie, which of the tied edges it holds may differ from another exact algorithm's.
#pragma once

#include <cstdint>
#include <vector>

namespace teflow::detail {

struct MstEdge {
  int64_t a = 0, b = 0;
  double weight = 0.0;
};

/// core[i] = distance from point i to its k-th nearest other point (k clamped to n − 1; 0 if n <=
/// 1). xyz: n rows of 3 doubles.
std::vector<double> CoreDistances(const double* xyz, int64_t n, int64_t k, int threads);

/// The n − 1 edges of an exact MST of the mutual-reachability graph, in the order found.
std::vector<MstEdge> MutualReachabilityMst(
    const double* xyz, int64_t n, const std::vector<double>& core, double alpha, int threads);

}  // namespace teflow::detail
