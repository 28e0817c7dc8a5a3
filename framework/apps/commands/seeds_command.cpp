// teflow seeds RUN... [--key K] [--out MD] [--noise-sd SD] [--only A,B] — several runs of one
// experiment summarised: each variant's mean ± sd and the paper's orderings, held or not. A RUN is
// a report.json, or several joined with '+' when one seed ran in parts (teflow-run --only).
#include <iostream>

#include "command.hpp"
#include "teflow/core/files.hpp"
#include "teflow/run/seed_summary.hpp"

namespace teflow_apps {
namespace {

class SeedsCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    CLI::App* command =
        app.add_subcommand("seeds",
                           "several runs of one experiment summarised: each variant's mean ± sd "
                           "and the paper's orderings, held or not");
    command
        ->add_option("reports",
                     reports_,
                     "report.json of each run, e.g. runs/seed-*/ablate_pool/report.json; a run "
                     "made in parts (teflow-run --only) is its reports joined with '+'")
        ->required();
    command->add_option("--key", key_, "metric key (default: bucketed_epe.dynamic.mean)");
    command->add_option("--out", out_, "also write the markdown to this file");
    command->add_option("--noise-sd",
                        noise_sd_,
                        "the sd to judge a variant with one run against (e.g. the seed spread "
                        "measured for the profile; "
                        "default 0: one run holds an ordering when its values are ordered)");
    command
        ->add_option("--only",
                     only_,
                     "summarise these variants, in this order (comma-separated; default: every "
                     "variant, in order of first appearance)")
        ->delimiter(',');
    return command;
  }

  int Run(const CommandContext&) override {
    const std::string text =
        teflow::SeedSummaryMarkdown(teflow::SummarizeReports(reports_, key_, noise_sd_, only_));
    std::cout << text;
    if (!out_.empty()) {
      teflow::WriteFileAtomically(out_, text);
      std::cout << "wrote " << out_ << "\n";
    }
    return 0;
  }

 private:
  std::vector<std::string> reports_, only_;
  std::string key_ = "bucketed_epe.dynamic.mean", out_;
  double noise_sd_ = 0;
};

}  // namespace

std::unique_ptr<Command> MakeSeedsCommand() { return std::make_unique<SeedsCommand>(); }

}  // namespace teflow_apps
