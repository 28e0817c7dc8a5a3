#include "teflow/api/supervisor.hpp"

#include <torch/torch.h>

namespace teflow {

Supervisor::~Supervisor() = default;

torch::Tensor TotalLoss(const std::vector<LossTerm>& terms) {
  torch::Tensor total = torch::zeros({});
  for (const LossTerm& term : terms) {
    if (!term.value.defined()) continue;
    total = total.to(term.value.device()) + term.weight * term.value;
  }
  return total;
}

}  // namespace teflow
