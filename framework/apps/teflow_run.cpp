// teflow-run — run an experiment YAML end to end (label, train, evaluate, report).
//
//   teflow-run experiments/ablate_pool.yaml [--profile smoke|cpu|paper] [--set a.b=v ...]
//              [--replace a.b=YAML ...] [--add-supervisor YAML ...]
//              [--only VARIANT[,VARIANT]] [--dry-run] [--resume]
//
// Exit codes: 0 ok, 1 error (message says what and where), 2 bad command line,
// 3 stopped at a stage this build does not have yet.
#include <iostream>

#include <CLI/CLI.hpp>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/version.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/runner.hpp"
#include "teflow/run/session.hpp"
#include "override_flags.hpp"

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  CLI::App app{"teflow-run " TEFLOW_VERSION_STRING
               ": run a teflow experiment (one YAML per paper table) end to end"};
  std::string file, profile, log_level = "info";
  std::vector<std::string> only, plugin_dirs;
  teflow_apps::OverrideFlags overrides;
  bool dry_run = false, resume = false;
  long long threads = -1;
  app.add_option("experiment", file, "experiment YAML, e.g. experiments/ablate_pool.yaml")->required();
  app.add_option("--profile", profile, "smoke | cpu | paper (default: the file's default_profile)");
  overrides.AddTo(&app);
  app.add_option("--only", only, "run only these variants (comma-separated)")->delimiter(',');
  app.add_flag("--dry-run", dry_run, "print the resolved plan of every variant and exit");
  app.add_flag("--resume", resume, "skip variants that finished earlier (their DONE marker) and continue the others from their checkpoint.pt (refused when the configuration changed)");
  app.add_option("--threads", threads, "LibTorch threads (0 = all cores; default: runtime.threads)");
  app.add_option("--plugin-dir", plugin_dirs, "extra plugin folder (repeatable)");
  app.add_option("--log-level", log_level, "debug | info | warn | error");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : teflow::kRunUsage;
  }

  try {
    teflow::SetLogLevel(teflow::ParseLogLevel(log_level));
    teflow::ExperimentRequest request;
    request.profile = profile;
    request.only = only;
    request.overrides = overrides.Parse();
    const teflow::ExperimentPlan plan = teflow::LoadExperiment(file, request);

    // Plugins are loaded before any tensor exists.
    std::vector<std::string> dirs = plan.variants.front().config.plugin_dirs();
    dirs.insert(dirs.end(), plugin_dirs.begin(), plugin_dirs.end());
    const teflow::PluginLoadReport report = teflow::LoadSessionPlugins(dirs);
    if (!report.failures.empty()) {
      std::cerr << "teflow-run: error: " << report.failures.size()
                << " plugin librar" << (report.failures.size() == 1 ? "y" : "ies")
                << " on the plugin path failed to load:" << teflow::DescribeLoadFailures(report);
      return teflow::kRunError;
    }
    if (!dry_run) {
      const int used = teflow::SetThreads(threads >= 0 ? threads : plan.variants.front().config.runtime().threads());
      TEFLOW_LOG(kInfo) << "LibTorch intra-op threads: " << used;
    }
    teflow::RunOptions options;
    options.dry_run = dry_run;
    options.resume = resume;
    return teflow::RunExperiment(plan, teflow::Registry::Global(), options, std::cout);
  } catch (const teflow::Error& e) {
    std::cerr << "teflow-run: error: " << e.what() << "\n";
    return teflow::kRunError;
  }
}
