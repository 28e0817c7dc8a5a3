// teflow plugins [--kind K] [KEY] — every plugin with kind, summary and library; KEY (kind/name)
// prints that plugin's options.
#include <algorithm>
#include <iomanip>
#include <iostream>

#include "command.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/run/session.hpp"

namespace teflow_apps {
namespace {

class PluginsCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext& context) override {
    CLI::App* command = app.add_subcommand(
        "plugins", "list plugins (kind, summary, library) or one plugin's options");
    command->add_option(
        "--kind", kind_, "only this kind: backbone | supervisor | segmenter | metric | solver");
    command->add_option("key", key_, "kind/name: print this plugin's options");
    command->add_option("--plugin-dir",
                        context.plugin_dirs,
                        "extra plugin folder, e.g. an out-of-tree build's plugins/ (repeatable)");
    return command;
  }

  int Run(const CommandContext& context) override {
    const teflow::PluginLoadReport report = teflow::LoadSessionPlugins(context.plugin_dirs);
    if (!key_.empty()) {
      PrintOptions();
      return 0;
    }
    const auto plugins = teflow::Registry::Global().List(kind_);
    for (const teflow::PluginInfo& p : plugins) {
      std::cout << p.Key() << (p.oracle ? "   [oracle: reads the ground truth]" : "") << "\n    "
                << p.summary << "\n    library: " << p.library << "\n";
    }
    std::cout << plugins.size() << " plugin(s) from " << report.searched.size()
              << " folder(s): " << teflow::JoinNames(report.searched) << "\n";
    if (!report.failures.empty()) {
      std::cerr << "\n"
                << report.failures.size() << " librar"
                << (report.failures.size() == 1 ? "y" : "ies")
                << " failed to load:" << teflow::DescribeLoadFailures(report);
      return 1;
    }
    return 0;
  }

 private:
  void PrintOptions() const {
    const std::size_t slash = key_.find('/');
    if (slash == std::string::npos) {
      throw teflow::ConfigError("plugin key '" + key_ +
                                "' must be kind/name, e.g. supervisor/flow_magnitude");
    }
    const teflow::PluginEntry& entry =
        teflow::Registry::Global().Find(key_.substr(0, slash), key_.substr(slash + 1));
    std::cout << entry.info.Key() << ": " << entry.info.summary
              << (entry.info.oracle
                      ? "\n  oracle: reads the ground truth; report rows that use it are marked"
                      : "")
              << "\n  library: " << entry.info.library
              << "\n  options (YAML key, type, default, meaning):\n";
    const auto docs = entry.describe_options();
    std::size_t key_width = 4, type_width = 4,
                default_width = 7;  // columns as wide as their longest entry
    for (const teflow::OptionDoc& d : docs) {
      key_width = std::max(key_width, d.key.size());
      type_width = std::max(type_width, d.type.size());
      default_width = std::max(default_width, d.default_value.size());
    }
    for (const teflow::OptionDoc& d : docs) {
      std::cout << "    " << std::left << std::setw(static_cast<int>(key_width + 2)) << d.key
                << std::setw(static_cast<int>(type_width + 2)) << d.type
                << std::setw(static_cast<int>(default_width + 2)) << d.default_value << d.doc
                << "\n";
    }
    const teflow::ConfigNode& sizes = entry.profile_sizes;
    if (sizes.size() > 0) {
      std::cout << "  sizes per profile (as an experiment's model, under the options it states; "
                   "teflow/run/model_sizes.hpp):\n";
      for (const std::string& profile : sizes.Keys())
        std::cout << "    " << profile << ": " << sizes.At(profile).ToFlow() << "\n";
    }
  }

  std::string kind_, key_;
};

}  // namespace

std::unique_ptr<Command> MakePluginsCommand() { return std::make_unique<PluginsCommand>(); }

}  // namespace teflow_apps
