#include "teflow/api/backbone.hpp"

#include <string>

#include <torch/torch.h>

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

const WindowFrame& RequireFrame(const Window& window, int offset, const char* owner) {
  for (const WindowFrame& f : window.frames)
    if (f.offset == offset) return f;
  std::string have;
  for (const WindowFrame& f : window.frames) have += (have.empty() ? "" : ", ") + std::to_string(f.offset);
  throw ShapeError(std::string(owner) + ": window " + window.scene + " frame " + std::to_string(window.frame_index) +
                   " has no frame at offset " + std::to_string(offset) + " (it has: " + (have.empty() ? "none" : have) +
                   "); the window builder must be given the backbone's Needs().frames");
}

}  // namespace teflow
