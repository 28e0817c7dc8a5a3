#include "command.hpp"

#include <iostream>

#include "teflow/run/session.hpp"

namespace teflow_apps {

teflow::PluginLoadReport LoadPluginsWarningOnFailures(const std::vector<std::string>& plugin_dirs) {
  teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
  if (!loaded.failures.empty())
    std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
  return loaded;
}

teflow::ExperimentPlan LoadOneVariant(const std::string& file,
                                      const std::string& profile,
                                      const std::string& variant,
                                      const std::vector<teflow::Override>& overrides) {
  teflow::ExperimentRequest request;
  request.profile = profile;
  if (!variant.empty()) request.only = {variant};
  request.overrides = overrides;
  return teflow::LoadExperiment(file, request);
}

}  // namespace teflow_apps
