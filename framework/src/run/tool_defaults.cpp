#include "teflow/run/tool_defaults.hpp"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_loader.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

constexpr const char* kRelative = "base/tool_defaults.yaml";

// <prefix>/share/teflow/experiments beside <prefix>/lib*/libteflow_core.so, whose plugin folder is
// <prefix>/lib*/teflow/plugins (BundledPluginDir).
std::string InstalledExperimentsDir() {
  const std::string plugins = BundledPluginDir();
  if (plugins.empty()) return "";
  const fs::path libdir = fs::path(plugins).parent_path().parent_path();
  return (libdir.parent_path() / "share" / "teflow" / "experiments").string();
}

// The file: the two sections the defaults come from (any other key is refused).
struct DefaultsFile {
  struct Eval {
    TEFLOW_ARG(std::vector<PluginRef>, metrics) = {};
    template <class V>
    void Visit(V& v) {
      TEFLOW_FIELD(v, metrics, "metric plugins");
    }
    void Validate(OptionsCheck& c) const {
      c.Require(!metrics_.empty(), "metrics", "[]", "at least one metric plugin");
    }
  };
  struct Labels {
    TEFLOW_ARG(std::vector<PluginRef>, chain) = {};
    template <class V>
    void Visit(V& v) {
      TEFLOW_FIELD(v, chain, "segmenters run in order");
    }
    void Validate(OptionsCheck& c) const {
      c.Require(!chain_.empty(), "chain", "[]", "at least one segmenter");
    }
  };
  TEFLOW_ARG(Eval, eval) = {};
  TEFLOW_ARG(Labels, labels) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, eval, "the metrics");
    TEFLOW_FIELD(v, labels, "the label chain");
  }
};

}  // namespace

std::vector<std::string> ToolDefaultsSearchPath() {
  std::vector<std::string> path;
  if (const char* env = std::getenv("TEFLOW_EXPERIMENTS"); env != nullptr && *env != '\0')
    path.push_back((fs::path(env) / kRelative).string());
  if (const std::string installed = InstalledExperimentsDir(); !installed.empty())
    path.push_back((fs::path(installed) / kRelative).string());
  path.push_back((fs::path(TEFLOW_SOURCE_EXPERIMENTS_DIR) / kRelative).string());
  return path;
}

ToolDefaults ReadToolDefaults(const std::string& file) {
  const ConfigNode root = LoadConfigFile(file);
  const DefaultsFile d = OptionsFromConfig<DefaultsFile>(root);
  ToolDefaults out;
  out.file = file;
  for (const PluginRef& m : d.eval().metrics()) out.metrics.push_back({m.name(), m.options()});
  out.label_chain = d.labels().chain();
  return out;
}

const ToolDefaults& LoadToolDefaults() {
  // A mutex rather than std::call_once: the search may throw, and the next call must search again.
  static std::mutex mutex;
  static std::optional<ToolDefaults> defaults;
  std::lock_guard<std::mutex> lock(mutex);
  if (defaults) return *defaults;
  const std::vector<std::string> path = ToolDefaultsSearchPath();
  for (const std::string& file : path) {
    if (fs::exists(file)) return defaults.emplace(ReadToolDefaults(file));
  }
  std::string searched;
  for (const std::string& file : path) searched += "\n  " + file;
  throw ConfigError(
      "no tool defaults file (the metrics and label chain the tools use when none is named); "
      "searched:" +
      searched + "\nset TEFLOW_EXPERIMENTS to a folder with base/tool_defaults.yaml");
}

}  // namespace teflow
