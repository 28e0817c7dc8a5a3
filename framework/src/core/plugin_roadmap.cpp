// The plugins teflow plans (DESIGN.md §1, the open issues) that this tree does not build yet: none
// today. When one is built, the registry finds it first and the note here is never shown; remove
// its line then.
#include "teflow/core/plugin_roadmap.hpp"

#include <algorithm>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/registry.hpp"

namespace teflow {
namespace {

std::mutex& RoadmapMutex() {
  static std::mutex m;
  return m;
}

std::vector<std::pair<std::string, std::string>>& Roadmap() {
  static std::vector<std::pair<std::string, std::string>> roadmap = {};
  return roadmap;
}

}  // namespace

void AddPlannedPlugin(const std::string& kind, const std::string& name, const std::string& note) {
  const std::lock_guard<std::mutex> lock(RoadmapMutex());
  Roadmap().emplace_back(kind + "/" + name, note);
}

std::string PlannedPluginNote(const std::string& kind, const std::string& name) {
  const std::string key = kind + "/" + name;
  const std::lock_guard<std::mutex> lock(RoadmapMutex());
  for (const auto& [k, note] : Roadmap())
    if (k == key) return note;
  return "";
}

std::vector<std::string> PlannedPluginKeys(const std::string& kind) {
  std::vector<std::string> keys;
  const std::lock_guard<std::mutex> lock(RoadmapMutex());
  for (const auto& entry : Roadmap())
    if (kind.empty() || entry.first.rfind(kind + "/", 0) == 0) keys.push_back(entry.first);
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace teflow
