// teflow/core/plugin_roadmap.hpp — plugins that are part of teflow's plan but not in this build
// (none today: every plugin of DESIGN.md §1 is built). The registry's lookups
// (PlannedPluginNote, PlannedPluginKeys in registry.hpp) suggest them and say "not built yet"
// instead of "no such plugin"; a build that leaves a plugin out on purpose (a packager without
// Ceres skipping segmenter/icp_poses, say) can name it here, and the tests use it.
#pragma once

#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

/// Adds `kind/name` with `note` to the planned plugins of this process (a registered plugin of that
/// name still wins: the note is shown only while it is missing).
TEFLOW_API void AddPlannedPlugin(const std::string& kind, const std::string& name, const std::string& note);

}  // namespace teflow
