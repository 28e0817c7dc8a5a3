// teflow eval --data DIR --pred KEY [--metrics a,b] [--index FILE] [--json OUT] [--csv OUT] —
// scores predictions stored in .h5 scenes (any codebase's) against their ground truth.
#include <iostream>

#include "command.hpp"
#include "teflow/core/files.hpp"
#include "teflow/eval/stored_predictions.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/tool_defaults.hpp"

namespace teflow_apps {
namespace {

class EvalCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    CLI::App* command =
        app.add_subcommand("eval", "score predictions stored under a key of the scenes' .h5 files");
    command->add_option("--data", data_, "folder of OpenSceneFlow .h5 scenes with ground truth")
        ->required();
    command
        ->add_option(
            "--pred",
            pred_,
            "dataset name of the predictions (absolute flow [N, 3]); 'flow' = the ground truth")
        ->required();
    command->add_option("--metrics",
                        metrics_,
                        "comma-separated metric plugins (default: eval.metrics of "
                        "experiments/base/tool_defaults.yaml)");
    command->add_option("--index",
                        index_,
                        "index_eval.pkl-style file (default: DIR/index_eval.pkl if present, else "
                        "every frame with ground "
                        "truth and a next frame)");
    command->add_option("--json", json_, "write every value by its dotted name to this JSON file");
    command->add_option("--csv", csv_, "write key,value rows to this CSV file");
    return command;
  }

  int Run(const CommandContext& context) override {
    LoadPluginsWarningOnFailures(context.plugin_dirs);
    teflow::SetThreads(0);
    teflow::StoredEvalRequest request;
    request.folder = data_;
    request.prediction = pred_;
    request.index = index_;
    request.metrics =
        metrics_.empty() ? teflow::LoadToolDefaults().metrics : teflow::ParseMetricList(metrics_);
    const teflow::EvalReport report = teflow::EvaluateStoredPredictions(request);
    std::cout << report.ToText();
    if (!json_.empty()) {
      teflow::WriteFileAtomically(json_, report.ToJson());
      std::cout << "wrote " << json_ << "\n";
    }
    if (!csv_.empty()) {
      teflow::WriteFileAtomically(csv_, report.ToCsv());
      std::cout << "wrote " << csv_ << "\n";
    }
    return 0;
  }

 private:
  std::string data_, pred_, metrics_, index_, json_, csv_;
};

}  // namespace

std::unique_ptr<Command> MakeEvalCommand() { return std::make_unique<EvalCommand>(); }

}  // namespace teflow_apps
