// teflow/core/config_loader.hpp — reading YAML files into ConfigNode trees.
//
// LoadConfigFile resolves `extends:` (a path or a list of paths, relative to the extending file):
// the bases are deep-merged in order, then the file itself is merged over them. Cycles and missing
// bases are errors naming the chain. YAML syntax errors become ConfigError with file:line:column.
//
// ParseOverride turns one `--set a.b.c=value` argument into (path, value); the value is parsed as
// YAML so `--set train.lr=2e-3`, `--set data.range=[-38.4,38.4]` and `--set x.name=foo` all work,
// and the resulting nodes carry the argument itself as their location. `--replace a.b=value`
// replaces the node instead of merging into it; `--add-supervisor VALUE` appends to supervisor.add.
#pragma once

#include <string>
#include <utility>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"

namespace teflow {

/// Parse YAML text; `origin` names it in locations and errors.
TEFLOW_API ConfigNode ParseYaml(const std::string& text, const std::string& origin);

/// Load a YAML file and resolve its `extends:` chain. The returned tree has no `extends` key.
TEFLOW_API ConfigNode LoadConfigFile(const std::string& path);

struct TEFLOW_API Override {
  /// kMerge (--set): a map value is deep-merged into the map at `path`, anything else replaces it;
  /// kReplace (--replace): the node at `path` is replaced whole (e.g. another supervisor without
  /// the inherited options); kAppend (--add-supervisor): `value` is appended to the list at `path`
  /// (created when absent).
  enum class Mode { kMerge, kReplace, kAppend };
  std::string path;  ///< dotted path, e.g. "supervisor.options.top_k"
  ConfigNode value;  ///< parsed YAML value; location = the argument
  Mode mode = Mode::kMerge;
};

/// Parse "a.b.c=value". Throws ConfigError for a missing '=', an empty or malformed path, or a
/// value that is not valid YAML. `origin` names the flag in messages and locations.
TEFLOW_API Override ParseOverride(const std::string& argument,
                                  const std::string& origin = "--set",
                                  Override::Mode mode = Override::Mode::kMerge);

/// `--add-supervisor YAML`: one `supervisor.add` entry ({name, weight, options}), appended.
/// Throws ConfigError when the value is not a map with a name.
TEFLOW_API Override ParseAddSupervisor(const std::string& yaml);

/// Apply overrides in order (later wins) onto `root` and recompute paths.
TEFLOW_API void ApplyOverride(ConfigNode& root, const Override& override_value);

}  // namespace teflow
