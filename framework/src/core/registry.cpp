#include "teflow/core/registry.hpp"

#include <algorithm>
#include <regex>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/suggest.hpp"

namespace teflow {

const std::vector<std::string>& PluginKinds() {
  static const std::vector<std::string> kinds = {
      "backbone", "supervisor", "segmenter", "metric", "solver"};
  return kinds;
}

struct Registry::Impl {
  std::vector<PluginEntry> entries;  // registration order
};

Registry::Registry() : impl_(std::make_unique<Impl>()) {}
Registry::~Registry() = default;

Registry& Registry::Global() {
  static Registry* registry = new Registry();  // leaked on purpose: outlives every plugin object
  return *registry;
}

namespace {
std::string LibraryName(const std::string& library) {
  return library.empty() ? "<linked into this program>" : library;
}

// Options::kProfileSizes parsed: a map from profile name to an options map that the plugin's
// Options accept (each resolved once here, so a misspelled key fails when the library loads).
ConfigNode ParseProfileSizes(const PluginEntry& entry) {
  if (entry.profile_sizes_yaml.empty()) return ConfigNode::Map();
  const std::string origin = entry.info.Key() + " Options::kProfileSizes";
  try {
    ConfigNode sizes = ParseYaml(entry.profile_sizes_yaml, origin);
    if (sizes.IsNull()) return ConfigNode::Map();
    if (!sizes.IsMap()) {
      throw ConfigError(origin + ": a map of profile name -> options, e.g. {smoke: {...}}; got a " +
                        sizes.TypeName());
    }
    for (const std::string& profile : sizes.Keys()) {
      const ConfigNode& options = sizes.At(profile);
      if (!options.IsMap()) {
        throw ConfigError(options.where().ToString() + ": " + profile +
                          ": an options map (key: value); got a " + options.TypeName());
      }
      ConfigNode located = options;
      located.SetPaths("model.options");
      entry.resolve_options(located);
    }
    return sizes;
  } catch (const ConfigError& e) {
    // The loader adds the library's path to a registration that fails.
    throw PluginLoadError("plugin " + entry.info.Key() +
                          " declares profile sizes its options refuse: " + e.what());
  }
}
}  // namespace

void Registry::Add(PluginEntry entry) {
  const PluginInfo& info = entry.info;
  const auto& kinds = PluginKinds();
  if (std::find(kinds.begin(), kinds.end(), info.kind) == kinds.end()) {
    throw PluginLoadError("plugin '" + info.name + "' from " + LibraryName(info.library) +
                          " has unknown kind '" + info.kind + "'" + DidYouMean(info.kind, kinds) +
                          "; kinds: " + JoinNames(kinds));
  }
  static const std::regex kName("[a-z][a-z0-9_]*");
  if (!std::regex_match(info.name, kName)) {
    throw PluginLoadError("plugin name '" + info.name + "' (" + info.kind + ", from " +
                          LibraryName(info.library) + ") is not snake_case ([a-z][a-z0-9_]*)");
  }
  for (const PluginEntry& e : impl_->entries) {
    if (e.info.kind == info.kind && e.info.name == info.name) {
      throw DuplicatePluginError("plugin " + info.Key() +
                                 " is registered twice:\n  first : " + LibraryName(e.info.library) +
                                 "\n  second: " + LibraryName(info.library) +
                                 "\n  hint  : remove one of the libraries from the plugin path, or "
                                 "rename one plugin");
    }
  }
  if (entry.profile_sizes.IsNull()) entry.profile_sizes = ParseProfileSizes(entry);  // once
  impl_->entries.push_back(std::move(entry));
}

bool Registry::Has(const std::string& kind, const std::string& name) const {
  for (const PluginEntry& e : impl_->entries)
    if (e.info.kind == kind && e.info.name == name) return true;
  return false;
}

const PluginEntry& Registry::Find(const std::string& kind,
                                  const std::string& name,
                                  const std::string& context) const {
  for (const PluginEntry& e : impl_->entries)
    if (e.info.kind == kind && e.info.name == name) return e;
  const std::string lead = context.empty() ? "" : context + ": ";
  const auto& kinds = PluginKinds();
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
    throw PluginNotFoundError(lead + "unknown plugin kind '" + kind + "'" +
                              DidYouMean(kind, kinds) + "; kinds: " + JoinNames(kinds));
  }
  const std::vector<std::string> names = Names(kind);
  std::string message = lead + "no " + kind + " plugin named '" + name + "'" +
                        DidYouMean(name, names) + "\n  available " + kind +
                        " plugins: " + JoinNames(names);
  // Another kind may have it (e.g. `model: {name: nsfp}` is a solver, not a backbone).
  for (const PluginEntry& e : impl_->entries) {
    if (e.info.name == name)
      message += "\n  note: " + e.info.Key() + " exists, with kind " + e.info.kind;
  }
  message += "\n  list them all with: teflow plugins";
  message += "\n  plugin folders searched: " + JoinNames(PluginSearchPath(), ", ") +
             " and an experiment's plugin_dirs; a plugin built elsewhere is found with "
             "--plugin-dir DIR or "
             "TEFLOW_PLUGIN_PATH=DIR (its build's plugins/ folder)";
  throw PluginNotFoundError(message);
}

std::vector<PluginInfo> Registry::List(const std::string& kind) const {
  std::vector<PluginInfo> out;
  for (const PluginEntry& e : impl_->entries)
    if (kind.empty() || e.info.kind == kind) out.push_back(e.info);
  std::sort(out.begin(), out.end(), [](const PluginInfo& a, const PluginInfo& b) {
    return a.Key() < b.Key();
  });
  return out;
}

std::vector<std::string> Registry::Names(const std::string& kind) const {
  std::vector<std::string> names;
  for (const PluginInfo& info : List(kind)) names.push_back(info.name);
  return names;
}

void Registry::MergeFrom(Registry& other, const std::string& library) {
  for (PluginEntry& e : other.impl_->entries) {
    e.info.library = library;
    Add(std::move(e));
  }
  other.impl_->entries.clear();
}

std::vector<const PluginEntry*> Registry::Entries() const {
  std::vector<const PluginEntry*> out;
  for (const PluginEntry& e : impl_->entries) out.push_back(&e);
  return out;
}

}  // namespace teflow
