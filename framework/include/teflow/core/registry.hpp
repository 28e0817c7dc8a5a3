// teflow/core/registry.hpp — the plugin registry, keyed "<kind>/<name>".
//
// The registry lives in libteflow_core.so (one process-wide instance behind Registry::Global()),
// never in a static library, so every plugin registers into the same table. Plugins do not call it
// directly: the TEFLOW_PLUGIN macro (teflow/core/plugin_abi.hpp) emits the registration entry point
// and the loader calls it with a staging registry, checks the entries against the plugin's
// descriptor, then moves them into Global() with the library path recorded.
//
// Kinds: backbone, supervisor, segmenter, metric, solver. Names are snake_case.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"

namespace teflow {

/// What `teflow plugins` shows for one plugin.
struct TEFLOW_API PluginInfo {
  std::string kind;
  std::string name;
  std::string summary;
  std::string library;  ///< the shared library it came from ("" when registered in-process)
  /// Reads the ground truth (TEFLOW_ORACLE_PLUGIN): a supervised loss or ground-truth labels. Only
  /// such plugins are given it, and the report marks every row that uses one.
  bool oracle = false;
  std::string Key() const { return kind + "/" + name; }
};

/// A registered plugin: its info and type-erased factories. The functions are plugin code; they
/// stay valid because plugin libraries are never unloaded.
struct TEFLOW_API PluginEntry {
  PluginInfo info;
  /// Build the plugin from its YAML options (validated by the plugin's Options struct). The
  /// pointer holds a std::shared_ptr<Interface> of the entry's kind.
  std::function<std::shared_ptr<void>(const ConfigNode& options)> create;
  /// Options struct built from YAML and written back: every field with its resolved value.
  std::function<ConfigNode(const ConfigNode& options)> resolve_options;
  /// Documentation of every option field.
  std::function<std::vector<OptionDoc>()> describe_options;
  /// The options each profile gives the plugin when it is an experiment's model, over its defaults
  /// (profile name -> options map; empty map when it declares none): the YAML of
  /// `Options::kProfileSizes`, parsed and checked against the options when the entry is added.
  /// teflow/run/model_sizes.hpp applies it; docs/writing-a-plugin.md, "Sizes per profile".
  std::string profile_sizes_yaml;
  ConfigNode profile_sizes;
};

namespace registry_detail {
template <class Options, class = void>
struct DeclaresProfileSizes : std::false_type {};
template <class Options>
struct DeclaresProfileSizes<Options, std::void_t<decltype(Options::kProfileSizes)>>
    : std::true_type {};
}  // namespace registry_detail

/// The kinds a plugin may have, in display order.
TEFLOW_API const std::vector<std::string>& PluginKinds();

class TEFLOW_API Registry {
 public:
  Registry();
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  /// The process-wide registry that the loader fills.
  static Registry& Global();

  /// Add an entry. Throws DuplicatePluginError naming both libraries when the key exists, and
  /// PluginLoadError for an unknown kind, a name that is not snake_case, or profile sizes that
  /// are not a map of option maps its Options accept.
  void Add(PluginEntry entry);

  /// Register `Impl` (derived from `Interface`, constructible from `Impl::Options`) as
  /// `<Interface::kKind>/<name>`. Called from the TEFLOW_PLUGIN entry point.
  template <class Interface, class Impl>
  void Register(const char* name, const char* summary, bool oracle = false);

  bool Has(const std::string& kind, const std::string& name) const;
  /// The entry of kind/name. Throws PluginNotFoundError listing every available key of that kind
  /// with a did-you-mean suggestion; `context` (e.g. "experiments/x.yaml:4:9: model.name") leads
  /// the message.
  const PluginEntry& Find(const std::string& kind,
                          const std::string& name,
                          const std::string& context = "") const;
  /// All plugins (of one kind when `kind` is not empty), sorted by key.
  std::vector<PluginInfo> List(const std::string& kind = "") const;
  /// Names registered under `kind`, sorted.
  std::vector<std::string> Names(const std::string& kind) const;
  /// Move every entry of `other` into this registry, recording `library` in each.
  void MergeFrom(Registry& other, const std::string& library);
  /// Entries, in registration order (for the loader's checks).
  std::vector<const PluginEntry*> Entries() const;

  /// Create a plugin instance of `Interface`'s kind from YAML options.
  template <class Interface>
  std::shared_ptr<Interface> Create(const std::string& name,
                                    const ConfigNode& options,
                                    const std::string& context = "") const {
    const PluginEntry& entry = Find(Interface::kKind, name, context);
    return std::static_pointer_cast<Interface>(entry.create(options));
  }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

template <class Interface, class Impl>
void Registry::Register(const char* name, const char* summary, bool oracle) {
  static_assert(std::is_base_of_v<Interface, Impl>, "Impl must derive from Interface");
  using Options = typename Impl::Options;
  static_assert(std::is_constructible_v<Impl, const Options&>,
                "a plugin class needs a constructor taking const Options&");
  PluginEntry entry;
  entry.info.kind = Interface::kKind;
  entry.info.name = name;
  entry.info.summary = summary;
  entry.info.oracle = oracle;
  entry.create = [](const ConfigNode& options) -> std::shared_ptr<void> {
    std::shared_ptr<Interface> object = std::make_shared<Impl>(OptionsFromConfig<Options>(options));
    return std::static_pointer_cast<void>(object);
  };
  entry.resolve_options = [](const ConfigNode& options) {
    return OptionsToConfig(OptionsFromConfig<Options>(options));
  };
  entry.describe_options = [] { return DescribeOptions<Options>(); };
  if constexpr (registry_detail::DeclaresProfileSizes<Options>::value)
    entry.profile_sizes_yaml = Options::kProfileSizes;
  Add(std::move(entry));
}

}  // namespace teflow
