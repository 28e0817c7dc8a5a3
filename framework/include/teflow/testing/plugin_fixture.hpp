// teflow/testing/plugin_fixture.hpp — a plugin's test builds its own plugin in one call
// (header-only). teflow_add_plugin(... TEST ...) compiles the test with TEFLOW_PLUGIN_FILE, the
// path of the plugin library under test; MakeTestPlugin loads it through the real loader (once)
// and builds `name` of kind K from YAML options, exactly as an experiment would:
//   auto model = teflow::testing::MakeTestPlugin<teflow::Backbone>("flow4d", "{model_size: 4}");
#pragma once

#include <memory>
#include <string>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/core/registry.hpp"

namespace teflow::testing {

/// The plugin `name` of kind K from the library `library` with the YAML options `yaml`.
template <class K>
std::shared_ptr<K> MakePluginFrom(const std::string& library,
                                  const std::string& name,
                                  const std::string& yaml = "{}") {
  PluginLoader::Global().LoadLibrary(library);
  return Registry::Global().Create<K>(name, ParseYaml(yaml, "test options"));
}

#ifdef TEFLOW_PLUGIN_FILE
/// The plugin under test (TEFLOW_PLUGIN_FILE) built as `name` of kind K from `yaml`.
template <class K>
std::shared_ptr<K> MakeTestPlugin(const std::string& name, const std::string& yaml = "{}") {
  return MakePluginFrom<K>(TEFLOW_PLUGIN_FILE, name, yaml);
}
#endif

}  // namespace teflow::testing
