// teflow — tools: list plugins and their options, print a resolved experiment configuration.
//
//   teflow plugins [--kind K] [KEY]       every plugin with kind, summary and library; KEY
//                                         (kind/name) prints that plugin's options
//   teflow config EXPERIMENT.yaml [--profile P] [--set a.b=v] [--replace a.b=YAML] [--add-supervisor YAML]
//                [--variant V]
//   teflow version
//   teflow label EXPERIMENT.yaml [--profile P] [--set a.b=v] [--variant V] [--split train|val]
//                [--viz DIR] [--viz-frame K]   run the experiment's label chain (cached sidecars)
//                [--into-scenes | --into-copies DIR]   and write the labels into the scene files
//                                         (OpenSceneFlow's dufo/dufocluster/... in each frame group)
//                [--nproc N]              the scenes shared out to N ranks (or a launcher's ranks)
//   teflow eval --data DIR --pred KEY [--metrics a,b] [--index FILE] [--json OUT] [--csv OUT]
//                                         score predictions stored in .h5 scenes (any codebase's)
//   teflow supervise --data DIR --scene S --frame T [--supervisor NAME] [--set key=v] [--json OUT]
//                [--experiment EXP.yaml [--profile P] [--variant V]] [--checkpoint model.pt]
//                [--backbone NAME [--backbone-set key=v]]
//                                         one window through a supervisor: every cluster's candidate
//                                         pool, votes, winner, target and error
//   teflow predict --checkpoint best.pt --data SOURCE [--out DIR] [--experiment EXP.yaml ...]
//                                         a trained backbone over any data: predictions in
//                                         OpenSceneFlow's layout, scored where there is ground truth
//                                         (predict_command.hpp)
//   teflow targets EXPERIMENT.yaml [--profile P] [--variant V[,W]] [--set a.b=v] [--max-windows N]
//                                         every variant's supervision targets and labels against the
//                                         ground truth, without training (targets.json per variant)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/core/version.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/eval/stored_predictions.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/label_export.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/objective_parts.hpp"
#include "teflow/run/seed_summary.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/supervise.hpp"
#include "data_parallel.hpp"
#include "override_flags.hpp"
#include "predict_command.hpp"
#include "teflow/run/targets_stage.hpp"
#include "teflow/viz/bev.hpp"

namespace {

int ListPlugins(const std::string& kind, const std::string& key, const teflow::PluginLoadReport& report) {
  const teflow::Registry& registry = teflow::Registry::Global();
  if (!key.empty()) {
    const std::size_t slash = key.find('/');
    if (slash == std::string::npos) {
      throw teflow::ConfigError("plugin key '" + key + "' must be kind/name, e.g. supervisor/flow_magnitude");
    }
    const teflow::PluginEntry& entry = registry.Find(key.substr(0, slash), key.substr(slash + 1));
    std::cout << entry.info.Key() << ": " << entry.info.summary
              << (entry.info.oracle ? "\n  oracle: reads the ground truth; report rows that use it are marked" : "")
              << "\n  library: " << entry.info.library
              << "\n  options (YAML key, type, default, meaning):\n";
    const auto docs = entry.describe_options();
    std::size_t key_width = 4, type_width = 4, default_width = 7;  // columns as wide as their longest entry
    for (const teflow::OptionDoc& d : docs) {
      key_width = std::max(key_width, d.key.size());
      type_width = std::max(type_width, d.type.size());
      default_width = std::max(default_width, d.default_value.size());
    }
    for (const teflow::OptionDoc& d : docs) {
      std::cout << "    " << std::left << std::setw(static_cast<int>(key_width + 2)) << d.key
                << std::setw(static_cast<int>(type_width + 2)) << d.type
                << std::setw(static_cast<int>(default_width + 2)) << d.default_value << d.doc << "\n";
    }
    return 0;
  }
  const auto plugins = registry.List(kind);
  for (const teflow::PluginInfo& p : plugins) {
    std::cout << p.Key() << (p.oracle ? "   [oracle: reads the ground truth]" : "") << "\n    " << p.summary
              << "\n    library: " << p.library << "\n";
  }
  std::cout << plugins.size() << " plugin(s) from " << report.searched.size() << " folder(s): "
            << teflow::JoinNames(report.searched) << "\n";
  const auto planned = teflow::PlannedPluginKeys(kind);
  std::vector<std::string> not_built;
  for (const std::string& k : planned) {
    const std::size_t slash = k.find('/');
    if (!registry.Has(k.substr(0, slash), k.substr(slash + 1))) not_built.push_back(k);
  }
  if (!not_built.empty()) std::cout << "planned, not built yet: " << teflow::JoinNames(not_built) << "\n";
  if (!report.failures.empty()) {
    std::cerr << "\n" << report.failures.size() << " librar" << (report.failures.size() == 1 ? "y" : "ies")
              << " failed to load:" << teflow::DescribeLoadFailures(report);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  // `teflow label ... --nproc N`: this process only starts the ranks and waits for them.
  std::vector<std::string> args(argv + 1, argv + argc);
  int nproc = 0;
  teflow::DistributedEnvironment env;
  if (std::find(args.begin(), args.end(), "label") != args.end()) {
    try {
      args = teflow_apps::ReadLaunch(args, nproc, env);
      if (nproc > 1) return teflow::LaunchLocalRanks("/proc/self/exe", args, nproc);
    } catch (const teflow::Error& e) {
      std::cerr << "teflow: error: " << e.what() << "\n";
      return 2;
    }
  }
  CLI::App app{"teflow " TEFLOW_VERSION_STRING ": tools of the teflow scene-flow framework"};
  app.require_subcommand(1);
  std::vector<std::string> plugin_dirs;
  std::string log_level = "info";
  app.add_option("--plugin-dir", plugin_dirs, "extra plugin folder (repeatable)");
  app.add_option("--log-level", log_level, "debug | info | warn | error");

  auto* plugins = app.add_subcommand("plugins", "list plugins (kind, summary, library) or one plugin's options");
  std::string kind, key;
  plugins->add_option("--kind", kind, "only this kind: backbone | supervisor | segmenter | metric | solver");
  plugins->add_option("key", key, "kind/name: print this plugin's options");
  plugins->add_option("--plugin-dir", plugin_dirs, "extra plugin folder, e.g. an out-of-tree build's plugins/ (repeatable)");

  auto* config = app.add_subcommand("config", "print the resolved configuration of an experiment variant");
  std::string file, profile, variant;
  teflow_apps::OverrideFlags config_overrides;
  config->add_option("experiment", file, "experiment YAML")->required();
  config->add_option("--profile", profile, "smoke | cpu | paper");
  config_overrides.AddTo(config);
  config->add_option("--variant", variant, "variant name (default: the first)");

  app.add_subcommand("version", "print versions");
  auto* synth = app.add_subcommand("synth", "generate synthetic scenes (OpenSceneFlow .h5) and print their statistics");
  std::string preset = "cpu", out_dir;
  int scenes = 1, frames = 40;
  unsigned long long seed = 42069;
  synth->add_option("--preset", preset, "av2 | nuscenes | cpu | smoke");
  synth->add_option("--scenes", scenes, "number of scenes");
  synth->add_option("--frames", frames, "frames per scene (10 Hz)");
  synth->add_option("--seed", seed, "world seed");
  synth->add_option("--out", out_dir, "folder for the .h5 files (omit to only print statistics)");
  bool synth_index = false;
  synth->add_flag("--index", synth_index, "also write index_total.pkl and index_eval.pkl into --out");
  auto* viz = app.add_subcommand("viz", "bird's-eye PNG of a frame of an .h5 scene, points coloured by flow");
  std::string viz_scene, viz_out = "frame.png", viz_key = "flow";
  int viz_frame = 0;
  double viz_range = 40.0, viz_max_flow = 1.0;
  bool viz_next = false;
  viz->add_option("scene", viz_scene, "OpenSceneFlow .h5 scene file")->required();
  viz->add_option("--frame", viz_frame, "frame index (0-based)");
  viz->add_option("--out", viz_out, "PNG file to write");
  viz->add_option("--key", viz_key, "flow (ground truth) or a prediction's method name");
  viz->add_option("--range", viz_range, "half width of the view (m)");
  viz->add_option("--max-flow", viz_max_flow, "colour-wheel radius (m/frame; 0 = per-frame maximum)");
  viz->add_flag("--next", viz_next, "draw frame t+1 underneath (moved into frame t)");
  auto* eval_cmd = app.add_subcommand("eval", "score predictions stored under a key of the scenes' .h5 files");
  std::string eval_data, eval_pred, eval_metrics, eval_index, eval_json, eval_csv;
  for (const teflow::MetricRequest& m : teflow::DefaultMetricRequests()) eval_metrics += (eval_metrics.empty() ? "" : ",") + m.name;
  eval_cmd->add_option("--data", eval_data, "folder of OpenSceneFlow .h5 scenes with ground truth")->required();
  eval_cmd->add_option("--pred", eval_pred, "dataset name of the predictions (absolute flow [N, 3]); 'flow' = the ground truth")
      ->required();
  eval_cmd->add_option("--metrics", eval_metrics, "comma-separated metric plugins")->capture_default_str();
  eval_cmd->add_option("--index", eval_index, "index_eval.pkl-style file (default: DIR/index_eval.pkl if present, else "
                                          "every frame with ground truth and a next frame)");
  eval_cmd->add_option("--json", eval_json, "write every value by its dotted name to this JSON file");
  eval_cmd->add_option("--csv", eval_csv, "write key,value rows to this CSV file");
  auto* label = app.add_subcommand("label", "run an experiment's label chain over its data (cached label sidecars)");
  std::string label_file, label_profile, label_variant, label_split = "train", label_viz;
  teflow_apps::OverrideFlags label_overrides;
  int label_viz_frame = -1;
  label->add_option("experiment", label_file, "experiment YAML (its data: and labels: sections)")->required();
  label->add_option("--profile", label_profile, "smoke | cpu | paper");
  label_overrides.AddTo(label);
  label->add_option("--variant", label_variant, "variant name (default: the first)");
  label->add_option("--split", label_split, "train | val")->check(CLI::IsMember({"train", "val"}));
  label->add_option("--viz", label_viz, "write one bird's-eye PNG of the labels per scene into this folder");
  label->add_option("--viz-frame", label_viz_frame, "frame drawn by --viz (default: the middle frame)");
  label->add_option("--nproc", nproc,
                    "share the scenes out to N ranks on this machine (a job's ranks started by torchrun, srun or mpirun "
                    "share them the same way; see README, \"Several processes and machines\")");
  bool label_into_scenes = false;
  std::string label_into_copies;
  auto* into_scenes = label->add_flag(
      "--into-scenes", label_into_scenes,
      "also write the labels into each frame group of the .h5 scene files (OpenSceneFlow names: dufo, dufocluster, "
      "cluster, nnd), so OpenSceneFlow's training reads them with ssl_label: seflow_auto; refused for read-only data");
  label->add_option("--into-copies", label_into_copies,
                    "like --into-scenes, but into labelled copies of the scenes in this folder (with index_total.pkl and "
                    "index_eval.pkl); works for any data source")
      ->excludes(into_scenes);
  auto* supervise = app.add_subcommand("supervise", "one window through a supervisor: candidates, votes, winner and target of every cluster");
  teflow::SuperviseRequest sup;
  std::vector<std::string> sup_sets, sup_backbone_sets, sup_adds;
  std::string sup_json;
  supervise->add_option("--data", sup.data, "folder of OpenSceneFlow .h5 scenes")->required();
  supervise->add_option("--scene", sup.scene, "scene name (file name, with or without .h5)")->required();
  supervise->add_option("--frame", sup.frame, "target frame t (0-based)")->required();
  supervise->add_option("--supervisor", sup.supervisor, "supervisor plugin")->capture_default_str();
  supervise->add_option("--set", sup_sets, "supervisor option, e.g. --set candidate_pool=external --set weights.chamfer=0 (repeatable)");
  supervise->add_option("--add-supervisor", sup_adds,
                        "add a supervisor's weighted terms, e.g. --add-supervisor '{name: smoothness, weight: 0.1}' (repeatable)");
  supervise->add_option("--history", sup.history, "past frames in the window")->capture_default_str();
  supervise->add_option("--range", sup.range, "xmin ymin zmin xmax ymax zmax (default: the backbone's point_cloud_range, else all)")
      ->expected(6);
  supervise->add_option("--labels", sup.labels,
                        "folder of label sidecars, e.g. the cache/labels-<hash>/ the runner logs (default: the scene's own "
                        "labels, else the label chain in memory)");
  supervise->add_option("--checkpoint", sup.checkpoint, "model.pt of a trained backbone (default: zero prediction)");
  supervise->add_option("--backbone", sup.backbone, "the checkpoint's backbone plugin");
  supervise->add_option("--backbone-set", sup_backbone_sets, "backbone option as trained, e.g. --backbone-set planes=16 (repeatable)");
  supervise->add_option("--json", sup_json, "write the whole record to this JSON file");
  std::string sup_experiment, sup_profile, sup_variant;
  supervise->add_option("--experiment", sup_experiment,
                        "take the supervisor, backbone and label chain from this experiment's variant (--set still applies)");
  supervise->add_option("--profile", sup_profile, "with --experiment: smoke | cpu | paper");
  supervise->add_option("--variant", sup_variant, "with --experiment: the variant (default: the first)");
  teflow_apps::PredictCommand predict;
  predict.AddTo(app);
  auto* targets = app.add_subcommand(
      "targets", "every variant's supervision targets and labels against the ground truth, without training");
  std::string targets_file, targets_profile;
  std::vector<std::string> targets_variants;
  teflow_apps::OverrideFlags targets_overrides;
  int64_t targets_max_windows = -1;
  targets->add_option("experiment", targets_file, "experiment YAML")->required();
  targets->add_option("--profile", targets_profile, "smoke | cpu | paper");
  targets->add_option("--variant", targets_variants, "only these variants (comma-separated; default: all)")->delimiter(',');
  targets_overrides.AddTo(targets);
  targets->add_option("--max-windows", targets_max_windows,
                      "at most this many windows per variant, whole scenes in order (default: targets.max_windows, 0 = all)");
  auto* seeds = app.add_subcommand(
      "seeds", "several runs of one experiment summarised: each variant's mean ± sd and the paper's orderings, held or not");
  std::vector<std::string> seeds_reports;
  std::string seeds_key = "bucketed_epe.dynamic.mean", seeds_out;
  seeds->add_option("reports", seeds_reports, "report.json of each run, e.g. runs/seed-*/ablate_pool/report.json")->required();
  seeds->add_option("--key", seeds_key, "metric key (default: bucketed_epe.dynamic.mean)");
  seeds->add_option("--out", seeds_out, "also write the markdown to this file");
  double seeds_noise_sd = 0;
  seeds->add_option("--noise-sd", seeds_noise_sd,
                    "the sd to judge a variant with one run against (e.g. the seed spread measured for the profile; default 0: "
                    "one run holds an ordering when its values are ordered)");
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    teflow_apps::QuietOtherRanks(env, teflow::ParseLogLevel(log_level));
    const std::string command = app.get_subcommands().front()->get_name();
    if (command == "version") {
      std::cout << "teflow " << TEFLOW_VERSION_STRING << ", LibTorch " << TEFLOW_TORCH_VERSION_MAJOR << "."
                << TEFLOW_TORCH_VERSION_MINOR << "\n";
      return 0;
    }
    if (command == "plugins") return ListPlugins(kind, key, teflow::LoadSessionPlugins(plugin_dirs));
    if (command == "label") {
      const teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
      if (!loaded.failures.empty()) std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
      teflow::ExperimentRequest request;
      request.profile = label_profile;
      if (!label_variant.empty()) request.only = {label_variant};
      request.overrides = label_overrides.Parse();
      const teflow::ExperimentPlan plan = teflow::LoadExperiment(label_file, request);
      const teflow::ExperimentConfig& c = plan.variants.front().config;
      if (c.labels().chain().empty()) throw teflow::ConfigError(label_file + ": labels.chain is empty: nothing to run");
      const int threads = teflow::SetThreads(teflow_apps::ThreadsForThisRank(c.runtime().threads()));
      const std::unique_ptr<teflow::ProcessGroup> group = teflow_apps::JoinLaunchedJob(env);
      // Rank 0 opens (for a synthetic source: generates) the scenes before the others read them.
      if (group && group->rank() > 0) group->Barrier(teflow::kStageWait);
      const teflow::DataSplit split = teflow::OpenDataSplit(c.data(), label_split);
      if (group && group->rank() == 0) group->Barrier(teflow::kStageWait);
      const teflow::LabelStageReport r = teflow::RunLabelStage(split, c.labels().chain(), c.data().cache_dir(),
                                                               threads, group.get());
      if (group && group->rank() > 0) return 0;  // rank 0 reports, exports and draws
      std::cout << split.description << "\nlabels (" << teflow::JoinNames(r.keys) << "): " << r.labelled
                << " scene(s) labelled"
                << (r.ranks > 1 ? " by " + std::to_string(r.ranks) + " ranks (" + std::to_string(r.labelled_here) + " by rank 0)"
                                : std::string())
                << ", " << r.cached << " from cache, in " << r.folder << "\n";
      for (const std::string& line : r.scene_lines) std::cout << "  " << line << "\n";
      if (label_into_scenes || !label_into_copies.empty()) {
        const teflow::LabelExportReport e = teflow::ExportLabelsToScenes(split, r.folder, label_into_copies);
        std::cout << "labels written into " << e.scenes << " scene file(s), " << e.frames << " frames, in " << e.folder
                  << ": " << (e.keys.empty() ? std::string("none") : teflow::JoinNames(e.keys)) << "\n";
        if (!e.ssl_labels.empty()) {
          std::cout << "  OpenSceneFlow reads them with ssl_label: " << teflow::JoinNames(e.ssl_labels, " or ") << "\n";
        }
        if (!e.kept_in_sidecar.empty()) {
          std::cout << "  kept in the sidecar only (not OpenSceneFlow labels): " << teflow::JoinNames(e.kept_in_sidecar)
                    << "\n";
        }
        std::cout << "  " << e.index << "\n";
        for (const std::string& w : e.warnings) std::cerr << "teflow: warning: " << w << "\n";
      }
      if (!label_viz.empty()) {
        std::filesystem::create_directories(label_viz);
        for (const auto& scene : split.scenes) {
          const teflow::SceneLabels labels = teflow::LoadSceneLabels(r.folder, *scene);
          const int64_t k = label_viz_frame >= 0 ? std::min<int64_t>(label_viz_frame, scene->size() - 1) : scene->size() / 2;
          const teflow::Frame f = scene->Read(k);
          const auto& l = labels.frames[static_cast<std::size_t>(k)];
          const torch::Tensor dynamic = l.count("dufo") ? l.at("dufo") : torch::Tensor();
          const torch::Tensor cluster = l.count("dufocluster") ? l.at("dufocluster") : torch::Tensor();
          teflow::BevOptions options;
          options.title(scene->name() + "  frame " + std::to_string(k) + " (" + f.key + ")  labels");
          const std::string png = (std::filesystem::path(label_viz) / (scene->name() + "-frame" + std::to_string(k) + ".png")).string();
          teflow::RenderBevLabels(f.points, dynamic, cluster, f.ground_mask, options).WritePng(png);
          std::cout << "wrote " << png << "\n";
        }
      }
      return 0;
    }
    if (command == "targets") {
      const teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
      if (!loaded.failures.empty()) std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
      teflow::ExperimentRequest request;
      request.profile = targets_profile;
      request.only = targets_variants;
      request.overrides = targets_overrides.Parse();
      const teflow::ExperimentPlan plan = teflow::LoadExperiment(targets_file, request);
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
          const teflow::LabelStageReport r = teflow::RunLabelStage(teflow::OpenDataSplit(c.data(), "train"), c.labels().chain(),
                                                                   c.data().cache_dir(), static_cast<int>(c.runtime().threads()));
          TEFLOW_LOG(kInfo) << "labels: " << r.labelled << " scene(s) labelled, " << r.cached << " from cache -> " << r.folder;
        }
        const std::string dir =
            (std::filesystem::path(c.runtime().output_dir()) / plan.meta().name() / v.name).string();
        rows.emplace_back(v.name, teflow::RunTargetsStage(v, teflow::Registry::Global(), dir, targets_max_windows));
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
      std::size_t width = 8;
      for (const auto& row : rows) width = std::max(width, row.first.size() + 2);
      std::cout << "\nSupervision targets and labels against the ground truth: " << plan.file << ", profile " << plan.profile
                << ", train split, zero prediction (m/frame; statistics over clusters moving in the ground truth)\n"
                << std::left << std::setw(static_cast<int>(width)) << "variant" << teflow::TargetQualityHeader()
                << "  windows  seconds\n";
      for (std::size_t i = 0; i < rows.size(); ++i) {
        char tail[64];
        std::snprintf(tail, sizeof tail, "  %-7lld  %.1f", static_cast<long long>(rows[i].second.windows), seconds[i]);
        std::cout << std::setw(static_cast<int>(width)) << rows[i].first << teflow::TargetQualityLine(rows[i].second) << tail << "\n";
      }
      for (const auto& row : rows)
        if (!row.second.note.empty()) std::cout << "  " << row.first << ": " << row.second.note << "\n";
      std::cout << "targets.json of each variant under "
                << (std::filesystem::path(plan.variants.front().config.runtime().output_dir()) / plan.meta().name()).generic_string()
                << "/\n";
      return 0;
    }
    if (command == "supervise") {
      const teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
      if (!loaded.failures.empty()) std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
      sup.threads = teflow::SetThreads(0);
      if (!sup_experiment.empty()) {
        teflow::ExperimentRequest request;
        request.profile = sup_profile;
        if (!sup_variant.empty()) request.only = {sup_variant};
        const teflow::ExperimentPlan plan = teflow::LoadExperiment(sup_experiment, request);
        const teflow::ExperimentConfig& c = plan.variants.front().config;
        if (supervise->count("--supervisor") == 0) {
          const std::vector<teflow::ObjectivePart> parts = teflow::ObjectiveParts(c.supervisor(), plan.variants.front().tree);
          sup.supervisor = c.supervisor().name();
          sup.supervisor_options = c.supervisor().options();
          sup.added.assign(parts.begin() + 1, parts.end());
        }
        if (supervise->count("--backbone") == 0 && !teflow::Registry::Global().Has("solver", c.model().name())) {
          sup.backbone = c.model().name();
          sup.backbone_options = c.model().options();
        }
        sup.label_chain = c.labels().chain();
        std::cout << "experiment " << plan.file << ", variant " << plan.variants.front().name << ", profile " << plan.profile << "\n";
      } else if (!sup_profile.empty() || !sup_variant.empty()) {
        throw teflow::ConfigError("--profile and --variant need --experiment");
      }
      for (const std::string& s : sup_sets) teflow::ApplyOverride(sup.supervisor_options, teflow::ParseOverride(s));
      for (const std::string& s : sup_adds) {
        const teflow::Override add = teflow::ParseAddSupervisor(s);
        sup.added.push_back(teflow::ObjectivePartOf(teflow::OptionsFromConfig<teflow::SupervisorTerm>(add.value),
                                                    add.value.where().ToString()));
      }
      for (const std::string& s : sup_backbone_sets) {
        teflow::ApplyOverride(sup.backbone_options, teflow::ParseOverride(s, "--backbone-set"));
      }
      const teflow::SuperviseResult result = teflow::RunSupervise(sup);
      std::cout << teflow::SuperviseText(result);
      if (!sup_json.empty()) {
        teflow::WriteFileAtomically(sup_json, teflow::SuperviseJson(sup, result));
        std::cout << "wrote " << sup_json << "\n";
      }
      return 0;
    }
    if (command == "predict") {
      const teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
      if (!loaded.failures.empty()) std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
      teflow::SetThreads(0);
      return predict.Run();
    }
    if (command == "eval") {
      const teflow::PluginLoadReport loaded = teflow::LoadSessionPlugins(plugin_dirs);
      if (!loaded.failures.empty()) std::cerr << "teflow: warning:" << teflow::DescribeLoadFailures(loaded);
      teflow::SetThreads(0);
      teflow::StoredEvalRequest request;
      request.folder = eval_data;
      request.prediction = eval_pred;
      request.index = eval_index;
      request.metrics = teflow::ParseMetricList(eval_metrics);
      const teflow::EvalReport report = teflow::EvaluateStoredPredictions(request);
      std::cout << report.ToText();
      if (!eval_json.empty()) {
        teflow::WriteFileAtomically(eval_json, report.ToJson());
        std::cout << "wrote " << eval_json << "\n";
      }
      if (!eval_csv.empty()) {
        teflow::WriteFileAtomically(eval_csv, report.ToCsv());
        std::cout << "wrote " << eval_csv << "\n";
      }
      return 0;
    }
    if (command == "viz") {
      const teflow::H5Scene scene(viz_scene);
      if (viz_frame < 0 || viz_frame >= scene.size()) {
        throw teflow::ConfigError("--frame " + std::to_string(viz_frame) + ": " + viz_scene + " has frames 0.." +
                                  std::to_string(scene.size() - 1));
      }
      const teflow::Frame f = scene.Read(viz_frame);
      torch::Tensor residual, overlay;
      const bool has_next = viz_frame + 1 < scene.size();
      teflow::Frame next;
      if (has_next) next = scene.Read(viz_frame + 1);
      torch::Tensor absolute;
      if (viz_key == "flow") {
        absolute = f.flow;
      } else if (f.extra.count(viz_key)) {
        absolute = f.extra.at(viz_key);
      } else {
        std::string keys;
        for (const auto& e : f.extra) keys += " " + e.first;
        throw teflow::ConfigError("--key " + viz_key + ": frame " + f.key + " of " + viz_scene +
                                  " has no such prediction; datasets besides the layout keys:" + keys);
      }
      if (absolute.defined() && has_next) {
        const torch::Tensor pose_flow = teflow::PoseFlow(f.points, f.pose, next.pose);
        residual = absolute - pose_flow;
      }
      if (viz_next && has_next) overlay = teflow::TransformPoints(next.points, teflow::RelativePose(next.pose, f.pose));
      teflow::BevOptions options;
      options.range(viz_range).max_flow(viz_max_flow).title(scene.name() + "  frame " + std::to_string(viz_frame) + " (" +
                                                          f.key + ")  " + viz_key + (residual.defined() ? "" : ": none"));
      teflow::RenderBev(f.points, residual, f.ground_mask, overlay, options).WritePng(viz_out);
      std::cout << "wrote " << viz_out << "\n";
      return 0;
    }
    if (command == "synth") {
      const teflow::SynthPreset p = teflow::SynthPresetNamed(preset);
      if (scenes < 1 || frames < 2) throw teflow::ConfigError("--scenes must be >= 1 and --frames >= 2");
      if (!out_dir.empty()) std::filesystem::create_directories(out_dir);
      std::vector<std::vector<teflow::Frame>> all;
      teflow::ProgressBar bar("synth " + preset, scenes);
      for (int i = 0; i < scenes; ++i) {
        all.push_back(teflow::GenerateSynthScene(p, seed, i, frames));
        if (!out_dir.empty()) {
          teflow::WriteH5Scene((std::filesystem::path(out_dir) / (all.back().front().scene + ".h5")).string(), all.back());
        }
        bar.Advance(1);
      }
      bar.Finish();
      std::cout << "preset " << preset << ", seed " << seed << ": " << teflow::ComputeSynthStats(all).ToText();
      if (!out_dir.empty()) std::cout << "wrote " << scenes << " scene(s) to " << out_dir << "\n";
      if (synth_index && !out_dir.empty()) {
        const auto total = teflow::BuildIndexTotal(out_dir);
        const auto eval = teflow::BuildIndexEval(out_dir);
        teflow::WriteIndexPkl((std::filesystem::path(out_dir) / "index_total.pkl").string(), total);
        teflow::WriteIndexPkl((std::filesystem::path(out_dir) / "index_eval.pkl").string(), eval);
        std::cout << "wrote index_total.pkl (" << total.size() << " frames) and index_eval.pkl (" << eval.size()
                  << " frames)\n";
        for (const std::string& line : teflow::IndexEvalShortfalls(out_dir, eval)) {
          std::cerr << "teflow: warning: " << line << "\n";
        }
      }
      return 0;
    }
    if (command == "seeds") {
      const std::string text = teflow::SeedSummaryMarkdown(teflow::SummarizeReports(seeds_reports, seeds_key, seeds_noise_sd));
      std::cout << text;
      if (!seeds_out.empty()) {
        teflow::WriteFileAtomically(seeds_out, text);
        std::cout << "wrote " << seeds_out << "\n";
      }
      return 0;
    }
    if (command == "config") {
      teflow::ExperimentRequest request;
      request.profile = profile;
      if (!variant.empty()) request.only = {variant};
      request.overrides = config_overrides.Parse();
      const teflow::ExperimentPlan plan = teflow::LoadExperiment(file, request);
      std::cout << "# " << plan.file << ", variant " << plan.variants.front().name << ", profile "
                << plan.profile << "\n"
                << plan.variants.front().tree.ToYaml();
      return 0;
    }
    std::cerr << "teflow " << command << ": not available yet in this build; see `teflow --help`\n";
    return 3;
  } catch (const teflow::Error& e) {
    std::cerr << "teflow: error: " << e.what() << "\n";
    return 1;
  }
}
