#include "teflow/train/optimizer_factory.hpp"

#include <torch/optim.h>

#include "fused_adam.hpp"
#include "teflow/core/named_factory.hpp"

namespace teflow {
namespace {

using Factory = NamedFactory<torch::optim::Optimizer, const std::vector<torch::Tensor>&, double>;

const Factory& Optimizers() {
  static const Factory factory(
      "train.optimizer",
      {{"adam",
        [](const std::vector<torch::Tensor>& p, double lr) {
          return std::make_unique<FusedAdam>(p, torch::optim::AdamOptions(lr));
        }},
       {"adamw", [](const std::vector<torch::Tensor>& p, double lr) {
          return std::make_unique<torch::optim::AdamW>(p, torch::optim::AdamWOptions(lr));
        }}});
  return factory;
}

}  // namespace

const std::vector<std::string>& OptimizerNames() { return Optimizers().names(); }

std::unique_ptr<torch::optim::Optimizer> MakeOptimizer(const std::string& name,
                                                       const std::vector<torch::Tensor>& parameters,
                                                       double lr) {
  return Optimizers().Make(name, parameters, lr);
}

}  // namespace teflow
