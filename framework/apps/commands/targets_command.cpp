// teflow targets EXPERIMENT.yaml [--profile P] [--variant V[,W]] [--set a.b=v] [--max-windows N] —
// every variant's supervision targets and labels against the ground truth, without training
// (targets.json per variant, and a table).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "command.hpp"
#include "override_flags.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/targets_stage.hpp"

namespace teflow_apps {
namespace {

class TargetsCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    CLI::App* command = app.add_subcommand("targets",
                                           "every variant's supervision targets and labels against "
                                           "the ground truth, without training");
    command->add_option("experiment", file_, "experiment YAML")->required();
    command->add_option("--profile", profile_, "smoke | cpu | paper");
    command
        ->add_option("--variant", variants_, "only these variants (comma-separated; default: all)")
        ->delimiter(',');
    overrides_.AddTo(command);
    command->add_option("--max-windows",
                        max_windows_,
                        "at most this many windows per variant, whole scenes in order (default: "
                        "targets.max_windows, 0 = all)");
    return command;
  }

  int Run(const CommandContext& context) override {
    LoadPluginsWarningOnFailures(context.plugin_dirs);
    teflow::ExperimentRequest request;
    request.profile = profile_;
    request.only = variants_;
    request.overrides = overrides_.Parse();
    teflow::ExperimentPlan plan = teflow::LoadExperiment(file_, request);
    teflow::SizeModels(plan, teflow::Registry::Global());
    teflow::SetThreads(plan.variants.front().config.runtime().threads());
    std::vector<std::pair<std::string, teflow::TargetQuality>> rows;
    std::vector<double> seconds;
    for (const teflow::VariantPlan& v : plan.variants) {
      const teflow::ExperimentConfig& c = v.config;
      if (teflow::Registry::Global().Has("solver", c.model().name())) {
        TEFLOW_LOG(kInfo) << "targets: " << v.name << ": skipped, solver/" << c.model().name()
                          << " is fitted at test time and has no supervision targets";
        continue;
      }
      const auto start = std::chrono::steady_clock::now();
      if (!c.labels().chain().empty()) {
        const teflow::LabelStageReport r =
            teflow::RunLabelStage(teflow::OpenDataSplit(c.data(), "train"),
                                  c.labels().chain(),
                                  c.data().cache_dir(),
                                  static_cast<int>(c.runtime().threads()));
        TEFLOW_LOG(kInfo) << "labels: " << r.labelled << " scene(s) labelled, " << r.cached
                          << " from cache -> " << r.folder;
      }
      const std::string dir =
          (std::filesystem::path(c.runtime().output_dir()) / plan.meta().name() / v.name).string();
      rows.emplace_back(v.name,
                        teflow::RunTargetsStage(v, teflow::Registry::Global(), dir, max_windows_));
      seconds.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    PrintTable(plan, rows, seconds);
    return 0;
  }

 private:
  static void PrintTable(const teflow::ExperimentPlan& plan,
                         const std::vector<std::pair<std::string, teflow::TargetQuality>>& rows,
                         const std::vector<double>& seconds) {
    std::size_t width = 8;
    for (const auto& row : rows) width = std::max(width, row.first.size() + 2);
    std::cout << "\nSupervision targets and labels against the ground truth: " << plan.file
              << ", profile " << plan.profile
              << ", train split, zero prediction (m/frame; statistics over clusters moving in the "
                 "ground truth)\n"
              << std::left << std::setw(static_cast<int>(width)) << "variant"
              << teflow::TargetQualityHeader() << "  windows  seconds\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      char tail[64];
      std::snprintf(tail,
                    sizeof tail,
                    "  %-7lld  %.1f",
                    static_cast<long long>(rows[i].second.windows),
                    seconds[i]);
      std::cout << std::setw(static_cast<int>(width)) << rows[i].first
                << teflow::TargetQualityLine(rows[i].second) << tail << "\n";
    }
    std::cout << "by class of the object a cluster mostly covers (moving clusters: count, median "
                 "/ mean EPE):\n";
    for (const auto& row : rows)
      std::cout << "  " << std::setw(static_cast<int>(width)) << row.first
                << teflow::TargetQualityByClass(row.second) << "\n";
    for (const auto& row : rows)
      if (!row.second.note.empty())
        std::cout << "  " << row.first << ": " << row.second.note << "\n";
    std::cout << "targets.json of each variant under "
              << (std::filesystem::path(plan.variants.front().config.runtime().output_dir()) /
                  plan.meta().name())
                     .generic_string()
              << "/\n";
  }

  std::string file_, profile_;
  std::vector<std::string> variants_;
  OverrideFlags overrides_;
  int64_t max_windows_ = -1;
};

}  // namespace

std::unique_ptr<Command> MakeTargetsCommand() { return std::make_unique<TargetsCommand>(); }

}  // namespace teflow_apps
