#include "teflow/losses/moved_cluster_target.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

torch::Tensor MovedClusterTarget(const torch::Tensor& dist2,
                                 const torch::Tensor& nn_dynamic,
                                 const torch::Tensor& displacement) {
  const int64_t n = dist2.size(0);
  if (nn_dynamic.size(0) != n || displacement.dim() != 2 || displacement.size(0) != n ||
      displacement.size(1) != 3) {
    throw ShapeError(
        "MovedClusterTarget: dist2 [C], nn_dynamic [C] and displacement [C, 3] must agree");
  }
  const torch::Tensor order = std::get<1>(dist2.sort(/*stable=*/true, 0, /*descending=*/true));
  const torch::Tensor hits = nn_dynamic.to(torch::kBool).index_select(0, order).nonzero();
  if (hits.size(0) == 0) return torch::Tensor();
  return displacement[order[hits[0][0].item<int64_t>()].item<int64_t>()];
}

}  // namespace teflow
