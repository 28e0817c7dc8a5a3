#include "teflow/api/backbone.hpp"

#include <torch/torch.h>

#include <string>
#include <utility>

#include "teflow/core/error.hpp"

namespace teflow {

Backbone::~Backbone() = default;

BackboneNeeds BackboneNeeds::ForFrames(int64_t num_frames, std::vector<double> range) {
  BackboneNeeds needs;
  needs.frames = {+1};
  for (int k = 1; k <= num_frames - 2; ++k) needs.frames.push_back(-k);
  needs.range = std::move(range);
  return needs;
}

std::vector<std::string> Backbone::ExtraOutputNames() const { return {}; }

BackboneOutputs Backbone::ForwardWithExtras(const Batch& batch) {
  BackboneOutputs out;
  out.flow = Forward(batch);
  return out;
}

torch::Device Backbone::ParameterDevice() const {
  const auto params = parameters();
  return params.empty() ? torch::Device(torch::kCPU) : params.front().device();
}

}  // namespace teflow
