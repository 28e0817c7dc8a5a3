// teflow — the framework's tools, one subcommand each (commands/<name>_command.cpp has its flags
// and what it does; this file only parses and dispatches):
//
//   teflow plugins [--kind K] [KEY]       every plugin with kind, summary and library; KEY
//                                         (kind/name) prints that plugin's options
//   teflow config EXPERIMENT.yaml [--profile P] [--set a.b=v] [--replace a.b=YAML]
//   [--add-supervisor YAML]
//                [--variant V]
//   teflow version
//   teflow label EXPERIMENT.yaml [--profile P] [--set a.b=v] [--variant V] [--split train|val]
//                [--viz DIR] [--viz-frame K]   run the experiment's label chain (cached sidecars)
//                [--into-scenes | --into-copies DIR]   and write the labels into the scene files
//                                         (OpenSceneFlow's dufo/dufocluster/... in each frame
//                                         group)
//                [--nproc N]              the scenes shared out to N ranks (or a launcher's ranks)
//   teflow eval --data DIR --pred KEY [--metrics a,b] [--index FILE] [--json OUT] [--csv OUT]
//                                         score predictions stored in .h5 scenes (any codebase's)
//   teflow supervise --data DIR --scene S --frame T [--supervisor NAME] [--set key=v] [--json OUT]
//                [--experiment EXP.yaml [--profile P] [--variant V]] [--checkpoint model.pt]
//                [--backbone NAME [--backbone-set key=v]]
//                                         one window through a supervisor: every cluster's
//                                         candidate pool, votes, winner, target and error
//   teflow predict --checkpoint best.pt --data SOURCE [--out DIR] [--experiment EXP.yaml ...]
//                                         a trained backbone over any data: predictions in
//                                         OpenSceneFlow's layout, scored where there is ground
//                                         truth
//   teflow targets EXPERIMENT.yaml [--profile P] [--variant V[,W]] [--set a.b=v] [--max-windows N]
//                                         every variant's supervision targets and labels against
//                                         the ground truth, without training (targets.json per
//                                         variant)
//   teflow stats DATA [--compare OTHER] [--json] [--frames] [--crop M]
//                                         what a data set looks like (ground, non-ground in the
//                                         crop, dynamic share, ranges, objects by class), and two
//                                         side by side
//   teflow view --data SOURCE [--pred NAME=FOLDER]... [--votes] --out DIR [--serve [--port P]]
//                                         an interactive 3-D viewer in the browser (a static
//                                         folder; --serve serves it on 127.0.0.1)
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
