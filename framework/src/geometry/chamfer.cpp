#include "teflow/geometry/chamfer.hpp"

#include <torch/torch.h>

#include <limits>

#include "teflow/core/error.hpp"
#include "teflow/geometry/device_nearest.hpp"

namespace teflow {

ChamferTerms TruncatedChamfer(const torch::Tensor& a,
                              const torch::Tensor& b,
                              double truncate,
                              int threads) {
  for (const auto* t : {&a, &b}) {
    if (!t->defined() || t->dim() != 2 || t->size(1) != 3 || t->size(0) == 0) {
      throw ShapeError("chamfer: point sets must be non-empty [N, 3], got " +
                       (t->defined() ? c10::str(t->sizes()) : std::string("undefined")));
    }
  }
  if (a.scalar_type() != b.scalar_type())
    throw ShapeError("chamfer: both point sets need the same dtype");
  ChamferTerms out;
  torch::Tensor found0, found1;  // only with τ > 0: a nearest neighbour within τ
  {
    torch::NoGradGuard no_grad;
    // The k-d tree on the CPU, LibTorch operations on a GPU (teflow/geometry/device_nearest.hpp).
    if (truncate > 0) {  // bounded searches: pairs beyond τ never enter the loss
      out.index0 =
          NearestWithinOnDevice(a, b, truncate, SearchPath::kAuto, threads).index.squeeze(1);
      out.index1 =
          NearestWithinOnDevice(b, a, truncate, SearchPath::kAuto, threads).index.squeeze(1);
      found0 = out.index0 >= 0;
      found1 = out.index1 >= 0;
    } else {
      out.index0 = NearestOnDevice(a, b, 1, SearchPath::kAuto, threads).index.squeeze(1);
      out.index1 = NearestOnDevice(b, a, 1, SearchPath::kAuto, threads).index.squeeze(1);
    }
  }
  const auto distances = [](const torch::Tensor& from,
                            const torch::Tensor& to,
                            const torch::Tensor& index,
                            const torch::Tensor& found) {
    if (!found.defined()) return (from - to.index_select(0, index.to(from.device()))).pow(2).sum(1);
    const torch::Tensor d =
        (from - to.index_select(0, index.clamp_min(0).to(from.device()))).pow(2).sum(1);
    return torch::where(found.to(from.device()),
                        d,
                        torch::full({}, std::numeric_limits<double>::infinity(), d.options()));
  };
  out.dist0 = distances(a, b, out.index0, found0);
  out.dist1 = distances(b, a, out.index1, found1);
  out.index0 = out.index0.to(a.device());
  out.index1 = out.index1.to(a.device());
  if (truncate > 0) {
    const torch::Tensor keep0 = out.dist0.detach() <= truncate,
                        keep1 = out.dist1.detach() <= truncate;
    out.loss =
        out.dist0.index({keep0}).mean() + out.dist1.index({keep1}).mean();  // NaN when none is kept
  } else {
    out.loss = out.dist0.mean() + out.dist1.mean();
  }
  return out;
}

}  // namespace teflow
