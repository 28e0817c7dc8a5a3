#include "teflow/data/scene_labels.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

bool SceneLabels::Has(int64_t frame, const std::string& key) const {
  return frame >= 0 && frame < static_cast<int64_t>(frames.size()) &&
         frames[static_cast<std::size_t>(frame)].count(key) > 0;
}

const torch::Tensor& SceneLabels::At(int64_t frame, const std::string& key) const {
  if (!Has(frame, key)) {
    throw DataError("labels: frame " + std::to_string(frame) + " has no label '" + key +
                    "' (an earlier link of labels.chain must produce it)");
  }
  return frames[static_cast<std::size_t>(frame)].at(key);
}

}  // namespace teflow
