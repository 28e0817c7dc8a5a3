#include "teflow/losses/window_labels.hpp"

#include <torch/torch.h>

namespace teflow {

torch::Tensor DynamicClusterMask(const Window& window) {
  const int64_t n = window.points.defined() ? window.points.size(0) : 0;
  torch::Tensor mask =
      window.dynamic.defined() ? window.dynamic.to(torch::kBool) : torch::zeros({n}, torch::kBool);
  if (window.cluster.defined()) mask = mask & (window.cluster > 0);
  return mask;
}

torch::Tensor FrameDynamicMask(const WindowFrame& frame) {
  const int64_t m = frame.points.defined() ? frame.points.size(0) : 0;
  return frame.dynamic.defined() ? frame.dynamic.to(torch::kBool) : torch::zeros({m}, torch::kBool);
}

torch::Tensor FrameDynamicClusterMask(const WindowFrame& frame) {
  torch::Tensor mask = FrameDynamicMask(frame);
  if (frame.cluster.defined()) mask = mask & (frame.cluster > 0);
  return mask;
}

torch::Tensor ZeroIfNan(const torch::Tensor& value) {
  return torch::nan_to_num(value, 0.0, 0.0, 0.0);
}

}  // namespace teflow
