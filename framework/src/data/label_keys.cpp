#include "teflow/data/label_keys.hpp"

namespace teflow {

const std::vector<OpenSceneFlowLabelKey>& OpenSceneFlowLabelKeys() {
  static const std::vector<OpenSceneFlowLabelKey> keys = {
      {"dufo", c10::ScalarType::Byte, "seflow_auto, seflowpp_auto"},
      {"dufocluster", c10::ScalarType::Short, "seflow_auto"},
      {"cluster", c10::ScalarType::Short, "seflowpp_auto"},
      {"nnd", c10::ScalarType::Byte, "seflowpp_auto"},
  };
  return keys;
}

const OpenSceneFlowLabelKey* FindOpenSceneFlowLabelKey(const std::string& key) {
  for (const OpenSceneFlowLabelKey& k : OpenSceneFlowLabelKeys())
    if (key == k.key) return &k;
  return nullptr;
}

}  // namespace teflow
