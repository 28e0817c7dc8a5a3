// command.hpp — one `teflow` subcommand: its flags (AddTo, bound to the command's own fields) and
// what it does (Run, after the command line is parsed). Each subcommand lives in its own file,
// <name>_command.cpp, and is made by the factory declared here from command_table.hpp.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "command_table.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/dist/launch_environment.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/supervise.hpp"

namespace teflow_apps {

/// What every subcommand shares: the app-wide flags and the launcher's environment.
struct CommandContext {
  std::vector<std::string> plugin_dirs;  ///< --plugin-dir (repeatable)
  std::string log_level = "info";        ///< --log-level
  teflow::DistributedEnvironment
      env;        ///< this rank's place in a launched job (teflow label --nproc)
  int nproc = 0;  ///< --nproc of teflow label (read before the parse)
};

class Command {
 public:
  virtual ~Command() = default;
  /// Adds the subcommand and its flags to `app`; returns it (parsed() says whether it was chosen).
  virtual CLI::App* AddTo(CLI::App& app, CommandContext& context) = 0;
  /// Runs the parsed command: the process's exit status. Throws teflow::Error on bad input.
  virtual int Run(const CommandContext& context) = 0;
};

/// Loads this session's plugins; libraries that fail to load are a warning on stderr (the command
/// may not need them).
teflow::PluginLoadReport LoadPluginsWarningOnFailures(const std::vector<std::string>& plugin_dirs);

/// The experiment `file` resolved for one variant (`variant`, or the first when empty) under
/// `profile` (empty = the file's default) with the command line's `overrides`, its model sized
/// for the profile from the plugins loaded (LoadPluginsWarningOnFailures first).
teflow::ExperimentPlan LoadOneVariant(const std::string& file,
                                      const std::string& profile,
                                      const std::string& variant,
                                      const std::vector<teflow::Override>& overrides = {});

/// "experiment FILE, variant V, profile P" on stdout: which variant a subcommand took.
void PrintVariantLine(const teflow::ExperimentPlan& plan);

/// A --data flag as a data.source: "h5:DIR", "kitti:DIR", "synth:P" as given; a bare folder is an
/// h5 folder. Throws ConfigError for anything else.
std::string DataSourceFlag(const std::string& given);

/// The supervisor (unless `keep_supervisor`), the backbone (unless `keep_backbone`; not for a
/// solver variant) and the label chain of the plan's first variant into `request` (`teflow
/// supervise --experiment`, `teflow view --votes --experiment`).
void TakeSuperviseSettings(const teflow::ExperimentPlan& plan,
                           teflow::SuperviseRequest& request,
                           bool keep_supervisor,
                           bool keep_backbone);

// Make<Name>Command() of every entry of command_table.hpp.
#define TEFLOW_DECLARE_COMMAND(Name) std::unique_ptr<Command> Make##Name##Command();
TEFLOW_COMMANDS(TEFLOW_DECLARE_COMMAND)
#undef TEFLOW_DECLARE_COMMAND

}  // namespace teflow_apps
