#include "teflow/geometry/chamfer.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/geometry/knn.hpp"

namespace teflow {

ChamferTerms TruncatedChamfer(const torch::Tensor& a, const torch::Tensor& b, double truncate, int threads) {
  for (const auto* t : {&a, &b}) {
    if (!t->defined() || t->dim() != 2 || t->size(1) != 3 || t->size(0) == 0) {
      throw ShapeError("chamfer: point sets must be non-empty [N, 3], got " +
                       (t->defined() ? c10::str(t->sizes()) : std::string("undefined")));
    }
  }
  if (a.scalar_type() != b.scalar_type()) throw ShapeError("chamfer: both point sets need the same dtype");
  ChamferTerms out;
  {
    torch::NoGradGuard no_grad;
    out.index0 = KdTree(b, KnnBackend::kCompact, 0, threads).Query(a, 1, threads).index.squeeze(1).to(a.device());
    out.index1 = KdTree(a, KnnBackend::kCompact, 0, threads).Query(b, 1, threads).index.squeeze(1).to(a.device());
  }
  out.dist0 = (a - b.index_select(0, out.index0)).pow(2).sum(1);
  out.dist1 = (b - a.index_select(0, out.index1)).pow(2).sum(1);
  if (truncate > 0) {
    const torch::Tensor keep0 = out.dist0.detach() <= truncate, keep1 = out.dist1.detach() <= truncate;
    out.loss = out.dist0.index({keep0}).mean() + out.dist1.index({keep1}).mean();  // NaN when none is kept
  } else {
    out.loss = out.dist0.mean() + out.dist1.mean();
  }
  return out;
}

}  // namespace teflow
