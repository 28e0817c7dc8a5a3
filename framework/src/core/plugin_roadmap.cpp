// The plugins teflow plans (DESIGN.md §1, the open issues) that this tree does not build yet. When
// one is built, the registry finds it first and the note here is never shown; remove its line then.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/registry.hpp"

namespace teflow {
namespace {

const std::vector<std::pair<std::string, std::string>>& Roadmap() {
  static const std::vector<std::pair<std::string, std::string>> roadmap = {
      {"supervisor/pseudo_labels", "ZeroFlow-style distillation of stored flows (a later issue)"},
  };
  return roadmap;
}

}  // namespace

std::string PlannedPluginNote(const std::string& kind, const std::string& name) {
  const std::string key = kind + "/" + name;
  for (const auto& [k, note] : Roadmap())
    if (k == key) return note;
  return "";
}

std::vector<std::string> PlannedPluginKeys(const std::string& kind) {
  std::vector<std::string> keys;
  for (const auto& entry : Roadmap())
    if (kind.empty() || entry.first.rfind(kind + "/", 0) == 0) keys.push_back(entry.first);
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace teflow
