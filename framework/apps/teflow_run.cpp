// teflow-run — run an experiment YAML end to end (label, train, evaluate, report).
//
//   teflow-run experiments/ablate_pool.yaml [--profile smoke|cpu|paper] [--set a.b=v ...]
//              [--replace a.b=YAML ...] [--add-supervisor YAML ...]
//              [--only VARIANT[,VARIANT]] [--dry-run] [--resume] [--nproc N]
//              [--only VARIANT --evaluate-only --checkpoint FILE]   one model file's numbers in
//                                                                  the report, without training
//
// Data-parallel: --nproc N starts N ranks of this command on this machine (teflow/dist/
// local_launcher.hpp); a command started by torchrun, srun or mpirun with their launch variables
// joins that job instead (teflow/dist/launch_environment.hpp). Rank 0 prints and writes everything.
//
// SIGTERM or SIGINT (a scheduler's preemption, Ctrl-C) stops the stage in progress where nothing
// is lost — training after its current step, with checkpoint.pt written — and exits with 128 + the
// signal's number (143, 130); --resume goes on from there. A second signal ends at once.
//
// Exit codes: 0 ok, 1 error (message says what and where), 2 bad command line,
// 3 stopped at a stage this build does not have yet.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "data_parallel.hpp"
#include "override_flags.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/core/version.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/runner.hpp"
#include "teflow/run/session.hpp"

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  // --nproc N: this process only starts the ranks and waits for them.
  int nproc = 0;
  std::vector<std::string> args(argv + 1, argv + argc);
  teflow::DistributedEnvironment env;
  try {
    args = teflow_apps::ReadLaunch(args, nproc, env);
    if (nproc > 1) return teflow::LaunchLocalRanks("/proc/self/exe", args, nproc);
  } catch (const teflow::Error& e) {
    std::cerr << "teflow-run: error: " << e.what() << "\n";
    return teflow::kRunUsage;
  }
  CLI::App app{"teflow-run " TEFLOW_VERSION_STRING
               ": run a teflow experiment (one YAML per paper table) end to end"};
  std::string file, profile, log_level = "info";
  std::vector<std::string> only, plugin_dirs;
  teflow_apps::OverrideFlags overrides;
  bool dry_run = false, resume = false, evaluate_only = false;
  std::string checkpoint;
  long long threads = -1, fault_kill_at_step = 0, fault_signal_at_step = 0;
  app.add_option("experiment", file, "experiment YAML, e.g. experiments/ablate_pool.yaml")
      ->required();
  app.add_option("--profile", profile, "smoke | cpu | paper (default: the file's default_profile)");
  overrides.AddTo(&app);
  app.add_option("--only", only, "run only these variants (comma-separated)")->delimiter(',');
  app.add_flag("--dry-run", dry_run, "print the resolved plan of every variant and exit");
  app.add_flag("--resume",
               resume,
               "skip variants that finished earlier (their DONE marker) and continue the others "
               "from their checkpoint.pt (refused when the configuration changed)");
  app.add_flag("--evaluate-only",
               evaluate_only,
               "no labels, no training: evaluate the --checkpoint model file as the one --only "
               "variant, into its folder "
               "and the report");
  app.add_option("--checkpoint",
                 checkpoint,
                 "with --evaluate-only: a best.pt or model.pt (of this or another run)");
  app.add_option(
      "--threads", threads, "LibTorch threads (0 = all cores; default: runtime.threads)");
  app.add_option("--plugin-dir", plugin_dirs, "extra plugin folder (repeatable)");
  app.add_option("--log-level", log_level, "debug | info | warn | error");
  app.add_option("--nproc",
                 nproc,
                 "data-parallel: start N ranks on this machine (see README, \"Several processes "
                 "and machines\")");
  app.add_option("--fault-kill-at-step",
                 fault_kill_at_step,
                 "testing: the trainer kills its own process with SIGKILL right after step N, as a "
                 "crash would (to test --resume)")
      ->group("Testing");
  app.add_option("--fault-signal-at-step",
                 fault_signal_at_step,
                 "testing: the trainer sends itself SIGTERM during step N, as a scheduler would "
                 "(to test the clean stop)")
      ->group("Testing");
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : teflow::kRunUsage;
  }

  try {
    teflow_apps::QuietOtherRanks(env, teflow::ParseLogLevel(log_level));
    if (evaluate_only != !checkpoint.empty()) {
      throw teflow::ConfigError(
          "--evaluate-only and --checkpoint FILE go together (evaluate FILE without training)");
    }
    teflow::ExperimentRequest request;
    request.profile = profile;
    request.only = only;
    request.overrides = overrides.Parse();
    teflow::ExperimentPlan plan = teflow::LoadExperiment(file, request);

    // Plugins are loaded before any tensor exists.
    std::vector<std::string> dirs = plan.variants.front().config.plugin_dirs();
    dirs.insert(dirs.end(), plugin_dirs.begin(), plugin_dirs.end());
    const teflow::PluginLoadReport report = teflow::LoadSessionPlugins(dirs);
    if (!report.failures.empty()) {
      std::cerr << "teflow-run: error: " << report.failures.size() << " plugin librar"
                << (report.failures.size() == 1 ? "y" : "ies")
                << " on the plugin path failed to load:" << teflow::DescribeLoadFailures(report);
      return teflow::kRunError;
    }
    teflow::SizeModels(plan, teflow::Registry::Global());
    if (!dry_run) {
      const int used = teflow::SetThreads(teflow_apps::ThreadsForThisRank(
          threads >= 0 ? threads : plan.variants.front().config.runtime().threads()));
      TEFLOW_LOG(kInfo) << "LibTorch intra-op threads: " << used
                        << " (the project's parallel loops run on "
                        << teflow::ThreadsInParallelLoops() << ")";
    }
    const std::unique_ptr<teflow::ProcessGroup> group =
        dry_run ? nullptr : teflow_apps::JoinLaunchedJob(env);
    teflow::RunOptions options;
    options.dry_run = dry_run;
    options.resume = resume;
    options.evaluate_checkpoint = checkpoint;
    options.fault_kill_at_step = fault_kill_at_step;
    options.fault_signal_at_step = fault_signal_at_step;
    options.group = group.get();
    // SIGTERM / SIGINT from here on: the stage in progress stops where nothing is lost.
    if (!dry_run) teflow::InstallStopHandlers();
    return teflow::RunExperiment(plan, teflow::Registry::Global(), options, std::cout);
  } catch (const teflow::StopRequested& e) {
    std::cerr << "teflow-run: " << e.what() << "\n";
    return 128 + e.signal();
  } catch (const teflow::Error& e) {
    std::cerr << "teflow-run: error: " << e.what() << "\n";
    return teflow::kRunError;
  }
}
