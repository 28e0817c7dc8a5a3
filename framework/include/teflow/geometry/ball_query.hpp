// teflow/geometry/ball_query.hpp — PointNet++'s ball query (Qi et al. 2017; the pointnet2
// ball_query op SemanticFlow's smoothness term calls): for every query, the FIRST k indexed points
// in index order whose squared distance is strictly below radius², not the k nearest.
//
// Rows with fewer than k such points are padded with the first one found (the op's convention);
// rows with none get -1 throughout (the op leaves them 0; a query that is itself an indexed point
// always finds itself). Squared distances in float32, as the op computes them. A uniform grid of
// `radius` cells finds the candidates; `threads` worker threads (0 = all cores) share the queries.
#pragma once

#include <torch/types.h>

#include <cstdint>

#include "teflow/core/export.hpp"

namespace teflow {

/// `queries` [Q, 3], `points` [M, 3] (any float dtype, CPU; cast to float32), radius > 0, k >= 1:
/// [Q, k] int64 rows of `points`. Throws ShapeError for bad shapes or arguments.
TEFLOW_API torch::Tensor BallQuery(const torch::Tensor& queries,
                                   const torch::Tensor& points,
                                   double radius,
                                   int64_t k,
                                   int threads = 0);

}  // namespace teflow
