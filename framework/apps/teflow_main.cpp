// teflow — the framework's tools, one subcommand each (commands/<name>_command.cpp has its flags
// and what it does; this file only parses and dispatches):
//
//   teflow plugins [KEY]      every plugin (kind, summary, library); KEY = kind/name: its options
//   teflow config EXP.yaml    the resolved configuration of one variant, as YAML
//   teflow version            the versions it was built with
//   teflow synth              synthetic scenes as OpenSceneFlow .h5 files, and their statistics
//   teflow stats DATA         what a data set looks like; --compare OTHER side by side
//   teflow viz SCENE.h5        a bird's-eye PNG of a frame, points coloured by flow
//   teflow eval               score predictions stored in .h5 scenes (any codebase's)
//   teflow label EXP.yaml     run an experiment's label chain (cached sidecars, or into the scenes)
//   teflow supervise          one window through a supervisor: every cluster's pool, votes, target
//   teflow predict            a trained backbone over any data, in OpenSceneFlow's layout
//   teflow targets EXP.yaml   every variant's supervision targets against the ground truth
//   teflow seeds REPORTS...    several runs of one experiment: mean ± sd, the orderings held
//   teflow view               the interactive 3-D viewer in the browser (--serve)
// `teflow SUB --help` prints each one's flags; docs/commands.md has them by task.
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
  commands.push_back(teflow_apps::MakePluginsCommand());
  commands.push_back(teflow_apps::MakeConfigCommand());
  commands.push_back(teflow_apps::MakeVersionCommand());
  commands.push_back(teflow_apps::MakeSynthCommand());
  commands.push_back(teflow_apps::MakeStatsCommand());
  commands.push_back(teflow_apps::MakeVizCommand());
  commands.push_back(teflow_apps::MakeEvalCommand());
  commands.push_back(teflow_apps::MakeLabelCommand());
  commands.push_back(teflow_apps::MakeSuperviseCommand());
  commands.push_back(teflow_apps::MakePredictCommand());
  commands.push_back(teflow_apps::MakeTargetsCommand());
  commands.push_back(teflow_apps::MakeSeedsCommand());
  commands.push_back(teflow_apps::MakeViewCommand());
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
