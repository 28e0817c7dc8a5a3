// teflow label EXPERIMENT.yaml [--profile P] [--set a.b=v] [--variant V] [--split train|val]
//              [--viz DIR] [--viz-frame K] [--into-scenes | --into-copies DIR] [--nproc N]
// runs the experiment's label chain (cached sidecars) and, when asked, writes the labels into the
// scene files (OpenSceneFlow's dufo/dufocluster/... in each frame group). With --nproc, or under
// a launcher, the scenes are shared out to the ranks.
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "data_parallel.hpp"
#include "override_flags.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/label_export.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/session.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow_apps {
namespace {

class LabelCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext& context) override {
    CLI::App* command = app.add_subcommand(
        "label", "run an experiment's label chain over its data (cached label sidecars)");
    command->add_option("experiment", file_, "experiment YAML (its data: and labels: sections)")
        ->required();
    command->add_option("--profile", profile_, "smoke | cpu | paper");
    overrides_.AddTo(command);
    command->add_option("--variant", variant_, "variant name (default: the first)");
    command->add_option("--split", split_, "train | val")->check(CLI::IsMember({"train", "val"}));
    command->add_option(
        "--viz", viz_, "write one bird's-eye PNG of the labels per scene into this folder");
    command->add_option(
        "--viz-frame", viz_frame_, "frame drawn by --viz (default: the middle frame)");
    command->add_option(
        "--nproc",
        context.nproc,
        "share the scenes out to N ranks on this machine (a job's ranks started by torchrun, srun "
        "or "
        "mpirun share them the same way; see README, \"Several processes and machines\")");
    CLI::Option* into_scenes =
        command->add_flag("--into-scenes",
                          into_scenes_,
                          "also write the labels into each frame group of the .h5 scene files "
                          "(OpenSceneFlow names: dufo, dufocluster, "
                          "cluster, nnd), so OpenSceneFlow's training reads them with ssl_label: "
                          "seflow_auto; refused for read-only data");
    command
        ->add_option("--into-copies",
                     into_copies_,
                     "like --into-scenes, but into labelled copies of the scenes in this folder "
                     "(with index_total.pkl "
                     "and index_eval.pkl); works for any data source")
        ->excludes(into_scenes);
    return command;
  }

  int Run(const CommandContext& context) override {
    LoadPluginsWarningOnFailures(context.plugin_dirs);
    const teflow::ExperimentPlan plan =
        LoadOneVariant(file_, profile_, variant_, overrides_.Parse());
    const teflow::ExperimentConfig& c = plan.variants.front().config;
    if (c.labels().chain().empty())
      throw teflow::ConfigError(file_ + ": labels.chain is empty: nothing to run");
    const int threads = teflow::SetThreads(ThreadsForThisRank(c.runtime().threads()));
    const std::unique_ptr<teflow::ProcessGroup> group = JoinLaunchedJob(context.env);
    // Rank 0 opens (for a synthetic source: generates) the scenes before the others read them.
    if (group && group->rank() > 0) group->Barrier(teflow::kStageWait);
    const teflow::DataSplit split = teflow::OpenDataSplit(c.data(), split_);
    if (group && group->rank() == 0) group->Barrier(teflow::kStageWait);
    const teflow::LabelStageReport r = teflow::RunLabelStage(
        split, c.labels().chain(), c.data().cache_dir(), threads, group.get());
    if (group && group->rank() > 0) return 0;  // rank 0 reports, exports and draws
    std::cout << split.description << "\nlabels (" << teflow::JoinNames(r.keys)
              << "): " << r.labelled << " scene(s) labelled"
              << (r.ranks > 1 ? " by " + std::to_string(r.ranks) + " ranks (" +
                                    std::to_string(r.labelled_here) + " by rank 0)"
                              : std::string())
              << ", " << r.cached << " from cache, in " << r.folder << "\n";
    for (const std::string& line : r.scene_lines) std::cout << "  " << line << "\n";
    if (into_scenes_ || !into_copies_.empty()) Export(split, r.folder);
    if (!viz_.empty()) Draw(split, r.folder);
    return 0;
  }

 private:
  void Export(const teflow::DataSplit& split, const std::string& folder) const {
    const teflow::LabelExportReport e = teflow::ExportLabelsToScenes(split, folder, into_copies_);
    std::cout << "labels written into " << e.scenes << " scene file(s), " << e.frames
              << " frames, in " << e.folder << ": "
              << (e.keys.empty() ? std::string("none") : teflow::JoinNames(e.keys)) << "\n";
    if (!e.ssl_labels.empty()) {
      std::cout << "  OpenSceneFlow reads them with ssl_label: "
                << teflow::JoinNames(e.ssl_labels, " or ") << "\n";
    }
    if (!e.kept_in_sidecar.empty()) {
      std::cout << "  kept in the sidecar only (not OpenSceneFlow labels): "
                << teflow::JoinNames(e.kept_in_sidecar) << "\n";
    }
    std::cout << "  " << e.index << "\n";
    for (const std::string& w : e.warnings) std::cerr << "teflow: warning: " << w << "\n";
  }

  void Draw(const teflow::DataSplit& split, const std::string& folder) const {
    std::filesystem::create_directories(viz_);
    for (const auto& scene : split.scenes) {
      const teflow::SceneLabels labels = teflow::LoadSceneLabels(folder, *scene);
      const int64_t k =
          viz_frame_ >= 0 ? std::min<int64_t>(viz_frame_, scene->size() - 1) : scene->size() / 2;
      const teflow::Frame f = scene->Read(k);
      const auto& l = labels.frames[static_cast<std::size_t>(k)];
      const torch::Tensor dynamic = l.count("dufo") ? l.at("dufo") : torch::Tensor();
      const torch::Tensor cluster = l.count("dufocluster") ? l.at("dufocluster") : torch::Tensor();
      teflow::BevOptions options;
      options.title(scene->name() + "  frame " + std::to_string(k) + " (" + f.key + ")  labels");
      const std::string png =
          (std::filesystem::path(viz_) / (scene->name() + "-frame" + std::to_string(k) + ".png"))
              .string();
      teflow::RenderBevLabels(f.points, dynamic, cluster, f.ground_mask, options).WritePng(png);
      std::cout << "wrote " << png << "\n";
    }
  }

  std::string file_, profile_, variant_, split_ = "train", viz_, into_copies_;
  OverrideFlags overrides_;
  int viz_frame_ = -1;
  bool into_scenes_ = false;
};

}  // namespace

std::unique_ptr<Command> MakeLabelCommand() { return std::make_unique<LabelCommand>(); }

}  // namespace teflow_apps
