#include "teflow/api/backbone.hpp"

#include <torch/torch.h>

#include <string>

#include "teflow/core/error.hpp"

namespace teflow {

Backbone::~Backbone() = default;

BackboneNeeds BackboneNeeds::ForFrames(int64_t num_frames) {
  BackboneNeeds needs;
  needs.frames = {+1};
  for (int k = 1; k <= num_frames - 2; ++k) needs.frames.push_back(-k);
  return needs;
}

torch::Device Backbone::ParameterDevice() const {
  const auto params = parameters();
  return params.empty() ? torch::Device(torch::kCPU) : params.front().device();
}

}  // namespace teflow
