// teflow — the framework's tools, one subcommand each: commands/command_table.hpp lists them,
// commands/<name>_command.cpp has each one's flags and what it does; this file only parses and
// dispatches. `teflow --help` lists them with a line each, `teflow SUB --help` one's flags;
// docs/commands.md has them by task.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/command.hpp"
#include "data_parallel.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/version.hpp"
#include "teflow/dist/local_launcher.hpp"

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  teflow_apps::CommandContext context;
  // `teflow label ... --nproc N`: this process only starts the ranks and waits for them.
  std::vector<std::string> args(argv + 1, argv + argc);
  if (std::find(args.begin(), args.end(), "label") != args.end()) {
    try {
      args = teflow_apps::ReadLaunch(args, context.nproc, context.env);
      if (context.nproc > 1) return teflow::LaunchLocalRanks("/proc/self/exe", args, context.nproc);
    } catch (const teflow::Error& e) {
      std::cerr << "teflow: error: " << e.what() << "\n";
      return 2;
    }
  }
  CLI::App app{"teflow " TEFLOW_VERSION_STRING ": tools of the teflow scene-flow framework"};
  app.require_subcommand(1);
  app.add_option("--plugin-dir", context.plugin_dirs, "extra plugin folder (repeatable)");
  app.add_option("--log-level", context.log_level, "debug | info | warn | error");
  std::vector<std::unique_ptr<teflow_apps::Command>> commands;
#define TEFLOW_MAKE_COMMAND(Name) commands.push_back(teflow_apps::Make##Name##Command());
  TEFLOW_COMMANDS(TEFLOW_MAKE_COMMAND)
#undef TEFLOW_MAKE_COMMAND
  std::vector<CLI::App*> subcommands;
  for (const auto& command : commands) subcommands.push_back(command->AddTo(app, context));
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    teflow_apps::QuietOtherRanks(context.env, teflow::ParseLogLevel(context.log_level));
    for (std::size_t i = 0; i < commands.size(); ++i)
      if (subcommands[i]->parsed()) return commands[i]->Run(context);
    std::cerr << "teflow: no command; see `teflow --help`\n";  // CLI11 requires one first
    return 2;
  } catch (const teflow::Error& e) {
    std::cerr << "teflow: error: " << e.what() << "\n";
    return 1;
  }
}
