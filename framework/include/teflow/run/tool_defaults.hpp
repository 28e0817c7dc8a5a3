// teflow/run/tool_defaults.hpp — the plugins the teflow tools use when neither the command line
// nor an experiment names them, read from experiments/base/tool_defaults.yaml, so that the engine
// names no plugin in code:
//   eval.metrics   teflow eval and teflow predict without --metrics, an experiment without
//                  eval.metrics
//   labels.chain   teflow supervise on a scene without labels and without --experiment
// The file is the first of
//   $TEFLOW_EXPERIMENTS/base/tool_defaults.yaml           (a folder of experiments of one's own)
//   <prefix>/share/teflow/experiments/base/tool_defaults.yaml   (beside the installed library)
//   <source tree>/experiments/base/tool_defaults.yaml     (the tree this build came from)
// that exists.
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/eval/evaluator.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

struct TEFLOW_API ToolDefaults {
  std::vector<MetricRequest> metrics;
  std::vector<PluginRef> label_chain;
  std::string file;  ///< where they were read from
};

/// The places searched, in order.
TEFLOW_API std::vector<std::string> ToolDefaultsSearchPath();

/// Reads the first file of ToolDefaultsSearchPath() (once per process). Throws ConfigError listing
/// the places searched when there is none, and the loader's errors (file:line:column) for a file
/// that does not parse or names an empty list.
TEFLOW_API const ToolDefaults& LoadToolDefaults();

/// Reads one tool-defaults file (what LoadToolDefaults() does with the one it finds).
TEFLOW_API ToolDefaults ReadToolDefaults(const std::string& file);

}  // namespace teflow
