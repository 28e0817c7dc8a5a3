// teflow/geometry/device_nearest.hpp — nearest neighbours on the device of the tensors.
//
// The k-d trees of teflow/geometry/knn.hpp live in host memory: for tensors on a GPU every search
// would copy both clouds to the host and back, and the losses' searches would cost more than the
// backbone. TorchNearest searches with LibTorch operations instead, on any device: for a block of
// queries (at most 2^24 query-point pairs at once) the squared distances to every point,
// ‖q‖² + ‖p‖² − 2 q·p (one matrix product, on clouds centred on the points' mean to keep float32
// precise), the k + 4 smallest by topk, their distances recomputed exactly from the coordinates,
// and the k smallest of those, ascending. So the result equals the k-d tree's except where two
// points are equally near (ties, either may be returned) — tested on random and LiDAR-like clouds.
//
// SearchPath chooses per call: kAuto = TorchNearest for CUDA tensors and the k-d tree otherwise;
// kTree and kTorch force one. ScopedSearchPath makes kAuto mean another path for a while (tests
// run the GPU path on the CPU with it, through the losses' own calls). Results are on the
// queries' device: dist2 [N, k] float32, index [N, k] int64.
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"
#include "teflow/geometry/knn.hpp"

namespace teflow {

enum class SearchPath { kAuto, kTree, kTorch };

/// The k nearest of `points` [M, 3] for every query [N, 3] through LibTorch operations (any device,
/// float32 or float64 inputs; computed in float32). Throws ShapeError for bad shapes or k > M.
TEFLOW_API KnnResult TorchNearest(const torch::Tensor& queries,
                                  const torch::Tensor& points,
                                  int k = 1);

/// The nearest point within squared distance `max_dist2`: index −1 and dist2 +inf where none is.
TEFLOW_API KnnResult TorchNearestWithin(const torch::Tensor& queries,
                                        const torch::Tensor& points,
                                        double max_dist2);

/// Whether `path` searches `queries` with TorchNearest (kAuto: CUDA tensors, or a
/// ScopedSearchPath).
TEFLOW_API bool UsesTorchSearch(SearchPath path, const torch::Tensor& queries);

/// k-NN on the path `path` chooses; results on the queries' device.
TEFLOW_API KnnResult NearestOnDevice(const torch::Tensor& queries,
                                     const torch::Tensor& points,
                                     int k = 1,
                                     SearchPath path = SearchPath::kAuto,
                                     int threads = 0);

/// The bounded 1-NN (KdTree::NearestWithin's contract) on the path `path` chooses; results on the
/// queries' device.
TEFLOW_API KnnResult NearestWithinOnDevice(const torch::Tensor& queries,
                                           const torch::Tensor& points,
                                           double max_dist2,
                                           SearchPath path = SearchPath::kAuto,
                                           int threads = 0);

/// While alive, kAuto resolves to `path` (kTree or kTorch) in this process. Not nested across
/// threads.
class TEFLOW_API ScopedSearchPath {
 public:
  explicit ScopedSearchPath(SearchPath path);
  ~ScopedSearchPath();
  ScopedSearchPath(const ScopedSearchPath&) = delete;
  ScopedSearchPath& operator=(const ScopedSearchPath&) = delete;

 private:
  SearchPath previous_;
};

}  // namespace teflow
