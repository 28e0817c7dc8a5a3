// teflow config EXPERIMENT.yaml [--profile P] [--set a.b=v] [--replace a.b=YAML]
//     [--add-supervisor YAML] [--variant V] — the resolved configuration of one variant, as YAML.
#include <iostream>

#include "command.hpp"
#include "override_flags.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow_apps {
namespace {

class ConfigCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    CLI::App* command =
        app.add_subcommand("config", "print the resolved configuration of an experiment variant");
    command->add_option("experiment", file_, "experiment YAML")->required();
    command->add_option("--profile", profile_, "smoke | cpu | paper");
    overrides_.AddTo(command);
    command->add_option("--variant", variant_, "variant name (default: the first)");
    return command;
  }

  int Run(const CommandContext& context) override {
    LoadPluginsWarningOnFailures(context.plugin_dirs);  // the model's size comes from its plugin
    const teflow::ExperimentPlan plan =
        LoadOneVariant(file_, profile_, variant_, overrides_.Parse());
    std::cout << "# " << plan.file << ", variant " << plan.variants.front().name << ", profile "
              << plan.profile << "\n"
              << plan.variants.front().tree.ToYaml();
    return 0;
  }

 private:
  std::string file_, profile_, variant_;
  OverrideFlags overrides_;
};

}  // namespace

std::unique_ptr<Command> MakeConfigCommand() { return std::make_unique<ConfigCommand>(); }

}  // namespace teflow_apps
