#include "teflow/api/extra_outputs.hpp"

#include <torch/torch.h>

#include <string>

#include "teflow/core/error.hpp"

namespace teflow {

const std::vector<torch::Tensor>& ExtraOutput(const ExtraOutputs& extras,
                                              const std::string& name,
                                              const Batch& batch,
                                              const std::string& plugin) {
  const auto it = extras.find(name);
  if (it == extras.end()) {
    std::string have;
    for (const auto& [key, value] : extras) have += (have.empty() ? "" : ", ") + key;
    throw ShapeError(plugin + ": the backbone gave no extra output '" + name + "' (it gave " +
                     (have.empty() ? std::string("none") : have) +
                     "); train it with a backbone that names '" + name +
                     "' in Backbone::ExtraOutputNames()");
  }
  const std::vector<torch::Tensor>& per_window = it->second;
  if (per_window.size() != batch.size()) {
    throw ShapeError(plugin + ": extra output '" + name + "' has " +
                     std::to_string(per_window.size()) + " tensors for " +
                     std::to_string(batch.size()) + " windows");
  }
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const Window& w = batch.windows[i];
    const torch::Tensor& t = per_window[i];
    const int64_t n = w.points.defined() ? w.points.size(0) : 0;
    if (!t.defined() || t.dim() < 1 || t.size(0) != n) {
      throw ShapeError(plugin + ": extra output '" + name + "' of window " + std::to_string(i) +
                       " (" + w.scene + ", frame " + std::to_string(w.frame_index) + ") is " +
                       (t.defined() ? c10::str(t.sizes()) : std::string("undefined")) +
                       "; expected [" + std::to_string(n) + ", ...], one row per point");
    }
  }
  return per_window;
}

}  // namespace teflow
