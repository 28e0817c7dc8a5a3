// teflow/run/objective_parts.hpp — an experiment's `supervisor:` section as the parts of its
// training objective (train/objective.hpp): the supervisor with weight 1, then every
// `supervisor.add` entry, each with the file:line:column (or command-line argument) that named it.
#pragma once

#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/train/objective.hpp"

namespace teflow {

/// `tree` is the variant's resolved YAML (VariantPlan::tree), for the locations.
TEFLOW_API std::vector<ObjectivePart> ObjectiveParts(const SupervisorSection& section,
                                                     const ConfigNode& tree);

/// One `supervisor.add` entry as a part, named at `where`.
TEFLOW_API ObjectivePart ObjectivePartOf(const SupervisorTerm& term, const std::string& where);

}  // namespace teflow
