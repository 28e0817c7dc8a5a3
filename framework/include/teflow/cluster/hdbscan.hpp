// teflow/cluster/hdbscan.hpp — HDBSCAN* clustering of 3-D points, with the semantics of
// scikit-learn-contrib/hdbscan in its exact mode (reference/labels-dufomap-hdbscan.md §4.1):
//
//   1. core(x)   = distance to the k-th nearest OTHER point, k = min_samples (0: min_cluster_size),
//                  clamped to n − 1;
//   2. mrd(a, b) = max(core(a), core(b), ‖a − b‖ / alpha);
//   3. the exact minimum spanning tree of the complete mrd graph (Borůvka over a float64 k-d tree:
//      per point the nearest point of another component, bounded by node boxes and the node's
//      smallest core distance; a point's previous answer is reused while still eligible);
//   4. the single-linkage dendrogram of the MST edges in ascending weight;
//   5. the condensed tree with λ = 1 / distance: a split is a true split only when both sides have
//      at least min_cluster_size points, otherwise the small side's points fall out;
//   6. stability S(C) = Σ (λ_leave − λ_birth(C)) · size over what leaves C;
//   7. excess-of-mass selection (leaves first, root excluded);
//   8. with cluster_selection_epsilon ε > 0: a selected cluster born below distance ε is replaced
//   by
//      its first ancestor born above ε, stopping below the root (Malzer & Baum);
//   9. every point gets the label of its nearest selected ancestor cluster, numbered 0..K−1 in
//      cluster-id order; points outside every selected cluster are noise (−1).
// Distances are float64 throughout, as the reference computes them. Exact MSTs differ only where
// mutual-reachability distances tie, so labels agree with the reference's exact mode up to ties
// (compare by adjusted Rand index, not label equality; the tests and bench/RESULTS.md do).
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <string>

#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"

namespace teflow {

struct TEFLOW_API HdbscanOptions {
  TEFLOW_ARG(int64_t, min_cluster_size) = 20;  ///< smallest cluster (points), >= 2
  TEFLOW_ARG(int64_t, min_samples) = 0;        ///< k of the core distance; 0 = min_cluster_size
  TEFLOW_ARG(double, cluster_selection_epsilon) = 0.0;  ///< metres; 0 = plain excess of mass
  TEFLOW_ARG(double, alpha) = 1.0;   ///< distance scaling of the mutual reachability
  TEFLOW_ARG(int64_t, threads) = 0;  ///< worker threads for the k-d tree queries; 0 = all cores

  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, min_cluster_size, "smallest cluster in points (>= 2)");
    TEFLOW_FIELD(v, min_samples, "neighbours of the core distance; 0 = min_cluster_size");
    TEFLOW_FIELD(v, cluster_selection_epsilon, "metres; clusters are not split below it (0 = off)");
    TEFLOW_FIELD(
        v, alpha, "mutual-reachability distance scaling (reference: 1.0 dufocluster, 1.1 cluster)");
    TEFLOW_FIELD(v, threads, "worker threads; 0 = all cores");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, min_cluster_size_ >= 2, min_cluster_size, "min_cluster_size >= 2");
    TEFLOW_REQUIRE(c, min_samples_ >= 0, min_samples, "min_samples >= 0");
    TEFLOW_REQUIRE(c, cluster_selection_epsilon_ >= 0, cluster_selection_epsilon, ">= 0");
    TEFLOW_REQUIRE(c, alpha_ > 0, alpha, "alpha > 0");
    TEFLOW_REQUIRE(c, threads_ >= 0, threads, "threads >= 0");
  }
};

struct TEFLOW_API HdbscanResult {
  torch::Tensor labels;         ///< [N] int64: −1 noise, 0..K−1 clusters
  int64_t clusters = 0;         ///< K
  torch::Tensor mst;            ///< [N−1, 3] float64 rows (a, b, mrd), ascending mrd
  torch::Tensor core_distance;  ///< [N] float64
};

/// points: [N, 3] float32 or float64, finite (a non-finite point is a ShapeError naming its row).
/// N < min_cluster_size (including 0 and 1) gives all noise, as no cluster can exist.
TEFLOW_API HdbscanResult Hdbscan(const torch::Tensor& points, const HdbscanOptions& options = {});

}  // namespace teflow
