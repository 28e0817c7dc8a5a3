// FusedAdam — torch::optim::Adam's update in one pass over every parameter, for the `adam`
// optimizer of train.optimizer (teflow/train/optimizer_factory.hpp). Internal to the library.
//
// Per parameter, as Adam (Kingma & Ba; LibTorch 1.13's Adam::step), step t, gradient g:
//   m ← β1·m + (1 − β1)·g,   v ← β2·v + (1 − β2)·g²,
//   p ← p − (lr / (1 − β1^t)) · m / (√v / √(1 − β2^t) + ε)
// LibTorch runs this as about ten tensor operations per parameter; a network of ~150 small
// parameter tensors then spends more time dispatching than computing. Here every element of
// every float32 parameter is updated in one parallel loop, in float arithmetic in the order
// above (equal to LibTorch's within float rounding: tests/train/test_fused_adam.cpp). The state is
// Adam's own (AdamParamState under the same keys), so checkpoints load into either. Weight
// decay, AMSGrad, sparse gradients or parameters (or moments) that are not contiguous float32 CPU
// tensors take Adam::step unchanged.
#pragma once

#include <torch/optim/adam.h>

#include <vector>

namespace teflow {

class FusedAdam : public torch::optim::Adam {
 public:
  FusedAdam(const std::vector<torch::Tensor>& parameters, torch::optim::AdamOptions options)
      : torch::optim::Adam(parameters, options) {}

  torch::Tensor step(LossClosure closure = nullptr) override;
};

}  // namespace teflow
