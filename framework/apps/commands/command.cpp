#include "command.hpp"

#include <filesystem>
#include <iostream>

#include "teflow/core/error.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/objective_parts.hpp"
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
  teflow::ExperimentPlan plan = teflow::LoadExperiment(file, request);
  teflow::SizeModels(plan, teflow::Registry::Global());
  return plan;
}

void PrintVariantLine(const teflow::ExperimentPlan& plan) {
  std::cout << "experiment " << plan.file << ", variant " << plan.variants.front().name
            << ", profile " << plan.profile << "\n";
}

std::string DataSourceFlag(const std::string& given) {
  for (const char* kind : {"h5:", "kitti:", "synth:"})
    if (given.rfind(kind, 0) == 0) return given;
  if (std::filesystem::is_directory(given)) return "h5:" + given;
  throw teflow::ConfigError("--data " + given +
                            ": not a folder; use synth:<preset>, h5:<folder> or kitti:<folder>");
}

void TakeSuperviseSettings(const teflow::ExperimentPlan& plan,
                           teflow::SuperviseRequest& request,
                           bool keep_supervisor,
                           bool keep_backbone) {
  const teflow::ExperimentConfig& c = plan.variants.front().config;
  if (!keep_supervisor) {
    const std::vector<teflow::ObjectivePart> parts =
        teflow::ObjectiveParts(c.supervisor(), plan.variants.front().tree);
    request.supervisor = c.supervisor().name();
    request.supervisor_options = c.supervisor().options();
    request.added.assign(parts.begin() + 1, parts.end());
  }
  if (!keep_backbone && !teflow::Registry::Global().Has("solver", c.model().name())) {
    request.backbone = c.model().name();
    request.backbone_options = c.model().options();
  }
  request.label_chain = c.labels().chain();
}

}  // namespace teflow_apps
