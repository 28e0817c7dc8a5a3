// teflow/train/objective.hpp — the training objective as the framework builds it: one supervisor
// plugin, or several composed (an experiment's `supervisor` plus its `supervisor.add` entries, e.g.
// TeFlow + a smoothness regulariser).
//
// Composition, for parts p = 1..P with weights w_p and terms (name_pk, value_pk, weight_pk):
//   terms  = concatenation over p of (name_p + "." + name_pk, value_pk, w_p · weight_pk)
//   total  = Σ_p w_p Σ_k weight_pk · value_pk          (TotalLoss of the terms: the weighted sum)
//   needs  = frames: the union of the parts' frames (sorted); dynamic / cluster labels and ground
//            truth: needed when any part needs them
//   Inspect / Targets: every part's cluster records, in part order.
// A single part with weight 1 is the plugin itself (its term names unchanged), so experiments
// without `add` train and log exactly as before.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/registry.hpp"

namespace teflow {

/// Whether a supervisor with these needs reads the label stage's labels.
inline bool NeedsLabels(const SupervisorNeeds& needs) {
  return needs.dynamic_labels || needs.cluster_labels || !needs.stored_flow.empty();
}

/// One supervisor of an objective.
struct TEFLOW_API ObjectivePart {
  std::string name;  ///< registry name (kind supervisor)
  ConfigNode options = ConfigNode::Map();
  double weight = 1.0;  ///< multiplies every term of this part
  std::string where;    ///< where it was named (file:line:column), for messages
};

/// Creates every part with CreateSupervisor (ground-truth access checked per part) and composes
/// them as above. Throws ConfigError for no parts, a negative or non-finite weight, or one
/// supervisor named twice (naming both places); PluginNotFoundError for an unknown name.
TEFLOW_API std::shared_ptr<Supervisor> CreateObjective(const Registry& registry,
                                                       const std::vector<ObjectivePart>& parts);

/// The composed supervisor itself (CreateObjective makes it for two or more parts, or one part
/// with a weight other than 1), for tests and tools that build the parts themselves.
TEFLOW_API std::shared_ptr<Supervisor> ComposeSupervisors(
    std::vector<std::shared_ptr<Supervisor>> parts,
    std::vector<std::string> names,
    std::vector<double> weights);

/// "supervisor/<name>" of every part registered as an oracle (TEFLOW_ORACLE_PLUGIN).
TEFLOW_API std::vector<std::string> OracleParts(const Registry& registry,
                                                const std::vector<ObjectivePart>& parts);

/// The parts' names joined with " + " (e.g. "teflow + 0.1 × smoothness"), for logs and reports.
TEFLOW_API std::string DescribeObjective(const std::vector<ObjectivePart>& parts);

}  // namespace teflow
