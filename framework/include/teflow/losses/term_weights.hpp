// teflow/losses/term_weights.hpp — the weights of the self-supervised loss terms that SeFlow,
// SeFlow++ and TeFlow share (OpenSceneFlow's add_seloss keys): YAML `weights: {chamfer: 1.0, ...}`.
#pragma once

#include <string>
#include <utility>

#include "teflow/core/options.hpp"

namespace teflow {

struct SelfSupervisedWeights {
  TEFLOW_ARG(double, chamfer) = 1.0;
  TEFLOW_ARG(double, static_flow) = 1.0;
  TEFLOW_ARG(double, dynamic_chamfer) = 1.0;
  TEFLOW_ARG(double, dynamic_cluster) = 1.0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, chamfer, "weight of the (multi-frame) chamfer term (0 = off)");
    TEFLOW_FIELD(v, static_flow, "weight of the static term (0 = off)");
    TEFLOW_FIELD(v, dynamic_chamfer, "weight of the dynamic chamfer (0 = off)");
    TEFLOW_FIELD(v, dynamic_cluster, "weight of the dynamic cluster term (0 = off)");
  }
  void Validate(OptionsCheck& c) const {
    for (const auto& [key, value] : {std::pair<const char*, double>{"chamfer", chamfer_},
                                     {"static_flow", static_flow_},
                                     {"dynamic_chamfer", dynamic_chamfer_},
                                     {"dynamic_cluster", dynamic_cluster_}}) {
      c.Require(value >= 0, std::string("weights.") + key, value, "weights >= 0");
    }
  }
};

}  // namespace teflow
