#include "teflow/run/objective_parts.hpp"

#include <string>

namespace teflow {
namespace {

std::string Where(const ConfigNode& tree, const std::string& path) {
  const ConfigNode* n = FindAtPath(tree, path);
  return n ? n->where().ToString() + ": " + path : path;
}

}  // namespace

std::vector<ObjectivePart> ObjectiveParts(const SupervisorSection& section,
                                          const ConfigNode& tree) {
  std::vector<ObjectivePart> parts;
  parts.push_back({section.name(), section.options(), 1.0, Where(tree, "supervisor.name")});
  for (std::size_t i = 0; i < section.add().size(); ++i) {
    parts.push_back(ObjectivePartOf(section.add()[i],
                                    Where(tree, "supervisor.add[" + std::to_string(i) + "].name")));
  }
  return parts;
}

ObjectivePart ObjectivePartOf(const SupervisorTerm& term, const std::string& where) {
  return {term.name(), term.options(), term.weight(), where};
}

}  // namespace teflow
