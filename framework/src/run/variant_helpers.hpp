// variant_helpers.hpp — small helpers the runner's planning, printing and execution share
// (framework/src/run/ only; not installed).
#pragma once

#include <filesystem>
#include <sstream>
#include <string>

#include "teflow/api/solver.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow::run_detail {

/// file:line:column of the node at `path` of a variant's tree, "<default>" when the file does not
/// set it.
inline std::string Where(const ConfigNode& tree, const std::string& path) {
  const ConfigNode* n = FindAtPath(tree, path);
  return n ? n->where().ToString() : "<default>";
}

inline std::filesystem::path VariantDir(const ExperimentPlan& plan, const VariantPlan& v) {
  return std::filesystem::path(v.config.runtime().output_dir()) / plan.meta().name() / v.name;
}

inline std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Whether the variant's model is an optimisation baseline (no labels, targets or training).
inline bool IsSolverVariant(const ExperimentConfig& c, const Registry& registry) {
  return registry.Has(Solver::kKind, c.model().name());
}

}  // namespace teflow::run_detail
