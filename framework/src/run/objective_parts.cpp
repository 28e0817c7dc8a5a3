#include "teflow/run/objective_parts.hpp"

#include <string>

namespace teflow {
namespace {

std::string Where(const ConfigNode& tree, const std::string& path) {
  const ConfigNode* n = FindAtPath(tree, path);
  return n ? n->where().ToString() + ": " + path : path;
}

}  // namespace

std::vector<ObjectivePart> ObjectiveParts(const SupervisorSection& section, const ConfigNode& tree) {
  std::vector<ObjectivePart> parts;
  parts.push_back({section.name(), section.options(), 1.0, Where(tree, "supervisor.name")});
  for (std::size_t i = 0; i < section.add().size(); ++i) {
    const SupervisorTerm& t = section.add()[i];
    parts.push_back({t.name(), t.options(), t.weight(), Where(tree, "supervisor.add[" + std::to_string(i) + "].name")});
  }
  return parts;
}

std::shared_ptr<Supervisor> CreateVariantObjective(const VariantPlan& v, const Registry& registry) {
  return CreateObjective(registry, ObjectiveParts(v.config.supervisor(), v.tree));
}

}  // namespace teflow
