// teflow/run/report.hpp — the experiment's results table: one row per variant, our numbers beside
// the paper's for every column of `experiment.columns`, and the relative change of the first
// column against the reference variant (ours and the paper's), plus a note of the profile and data;
// rows that use the ground truth (oracle plugins) are marked; a second table gives every row's
// target and label quality (teflow/eval/target_quality.hpp).
// Written by the runner as runs/<experiment>/report.md, report.csv and report.json.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

struct TEFLOW_API VariantResult {
  std::string name;
  std::string status = "ok";             ///< "ok", or why there are no numbers ("failed: ...")
  std::map<std::string, double> values;  ///< metric key -> value (NaN when undefined)
  ConfigNode paper = ConfigNode::Map();  ///< column key -> the paper's number
  /// Why the row shows no paper numbers although the file has them (VariantPlan::paper_withheld).
  std::string paper_withheld;
  /// Target and label quality before training (TargetQuality::Values(): "targets.epe_median", ...);
  /// empty when not measured, with `targets_note` saying why (or what is missing).
  std::map<std::string, double> targets;
  std::string targets_note;
  /// The plugins of this row that read the ground truth (e.g. "supervisor/deflow"); the report
  /// marks the row.
  std::vector<std::string> oracle;
  /// The weights scored and how they were chosen (e.g. "best.pt (step 864, epoch 6, the lowest
  /// … on the select split, scenes apart from those scored here)"); empty for solvers.
  std::string weights;
  int64_t steps = 0;
  int ranks = 1;  ///< processes that trained it (a data-parallel job: each step's batch is ranks ×
                  ///< train.batch_size)
  double train_seconds = 0;
  double eval_seconds = 0;
};

struct TEFLOW_API ExperimentReport {
  std::string markdown;
  std::string csv;
  std::string json;
};

TEFLOW_API ExperimentReport BuildReport(const ExperimentPlan& plan,
                                        const std::vector<VariantResult>& results);

/// The "metrics" map of an EvalReport::ToJson() text (null -> NaN).
TEFLOW_API std::map<std::string, double> ReadMetricsJson(const std::string& json_text,
                                                         const std::string& origin);

}  // namespace teflow
