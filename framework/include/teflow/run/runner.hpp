// teflow/run/runner.hpp — executes an ExperimentPlan stage by stage.
//
// Stages, in order: config (every plugin resolved, its options validated) -> data -> labels ->
// train -> eval -> report. --dry-run prints the resolved plan of every variant and runs nothing.
// The implementation is split by concern: plugin_resolution.cpp (ResolvePlugins), plan_printer.cpp
// (PrintPlan), runner.cpp (the stages).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

/// Exit codes of teflow-run.
enum RunExit : int {
  kRunOk = 0,
  kRunError = 1,  ///< a teflow::Error (bad config, plugin missing, bad data)
  kRunUsage = 2   ///< bad command line
};

class ProcessGroup;

struct TEFLOW_API RunOptions {
  bool dry_run = false;
  bool resume = false;
  /// Data-parallel (teflow-run --nproc N, or a launcher's variables): this rank's group. Rank 0
  /// runs the config, data and label stages while the others wait, then every rank trains each
  /// variant on its shard (teflow/train/trainer.hpp); rank 0 alone measures targets, evaluates,
  /// runs solver variants and writes the report. Any failure ends the whole job (a variant that
  /// fails on one rank cannot go on on the others).
  ProcessGroup* group = nullptr;
  /// teflow-run --evaluate-only --checkpoint FILE: the one selected variant is not trained; its
  /// backbone gets FILE's weights (checked against the file's record, teflow/train/model_file.hpp)
  /// and is evaluated as after training, into the variant's folder and the report. A folder that
  /// holds a trained run is refused (nothing finished is overwritten). Empty = train as usual.
  std::string evaluate_checkpoint;
  /// Testing (teflow-run --fault-kill-at-step N): every variant's training kills its own process
  /// with SIGKILL right after step N (teflow/train/observers.hpp KillAtStep), as a crash would;
  /// 0 = never. The resume test uses it.
  int64_t fault_kill_at_step = 0;
  /// Testing (teflow-run --fault-signal-at-step N): the training sends its own process SIGTERM
  /// during step N (KillAtStep with SIGTERM), as a scheduler would; 0 = never.
  int64_t fault_signal_at_step = 0;
};

/// How one plugin named by a variant resolves against the registry.
struct TEFLOW_API ResolvedPlugin {
  std::string kind;
  std::string name;
  std::string yaml_path;  ///< e.g. "labels.chain[1]"
  std::string where;      ///< file:line:column of its name
  ConfigNode options;     ///< resolved (all fields)
};

/// Throws Error when `variant`'s model has not been sized (SizeModels, teflow/run/model_sizes.hpp):
/// every stage that builds a model calls it first.
TEFLOW_API void RequireSized(const VariantPlan& variant);

/// Resolve every plugin of a variant and validate its options; a name the registry does not have
/// throws PluginNotFoundError with the available names. The variant must be sized.
TEFLOW_API std::vector<ResolvedPlugin> ResolvePlugins(const VariantPlan& variant,
                                                      const Registry& registry);

/// Write the human-readable plan of every variant.
TEFLOW_API void PrintPlan(const ExperimentPlan& plan, const Registry& registry, std::ostream& out);

/// Run the plan; returns a RunExit code. Throws teflow::Error for user errors.
TEFLOW_API int RunExperiment(const ExperimentPlan& plan,
                             const Registry& registry,
                             const RunOptions& options,
                             std::ostream& out);

}  // namespace teflow
