// teflow/train/optimizer_factory.hpp — the optimizer that train.optimizer names.
//
//   adam   torch::optim::Adam  (lr; betas 0.9, 0.999; eps 1e-8; no weight decay), its update
//          fused into one pass over every parameter (src/train/fused_adam.hpp; Adam's state,
//          so checkpoints load into either)
//   adamw  torch::optim::AdamW (lr; betas 0.9, 0.999; eps 1e-8; weight decay 0.01)
//
// The trainer sets the learning rate of every parameter group once per epoch
// (teflow/train/lr_schedule.hpp); `lr` here is the one it starts with.
#pragma once

#include <torch/types.h>

#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace torch::optim {
class Optimizer;
}

namespace teflow {

/// The names MakeOptimizer accepts, in the order errors and `--options` list them.
TEFLOW_API const std::vector<std::string>& OptimizerNames();

/// Throws ConfigError naming train.optimizer and the accepted names for an unknown `name`.
TEFLOW_API std::unique_ptr<torch::optim::Optimizer> MakeOptimizer(
    const std::string& name, const std::vector<torch::Tensor>& parameters, double lr);

}  // namespace teflow
