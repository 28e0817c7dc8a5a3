#include "teflow/run/runner.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>

#include "teflow/api/backbone.hpp"
#include "teflow/api/segmenter.hpp"
#include "teflow/api/solver.hpp"
#include "teflow/api/supervisor.hpp"
#include "teflow/api/window_needs.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/dist/gradient_averager.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/eval/evaluate_solver.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/objective_parts.hpp"
#include "teflow/run/report.hpp"
#include "teflow/run/targets_stage.hpp"
#include "teflow/run/tool_defaults.hpp"
#include "teflow/train/model_file.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/trainer.hpp"
#include "variant_helpers.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;
using run_detail::IsSolverVariant;
using run_detail::Number;
using run_detail::VariantDir;
using run_detail::Where;

// DONE holds "steps N\nranks R\ntrain_seconds S\neval_seconds E\n" and, for a trained or
// loaded backbone, "weights <which weights were scored>\n" (the report's "Weights scored" line).
void ReadDone(const fs::path& path, VariantResult& r) {
  std::istringstream in(ReadFileText(path.string()));
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t space = line.find(' ');
    if (space == std::string::npos) continue;
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    if (key == "weights") {
      r.weights = value;
      continue;
    }
    const double number = std::strtod(value.c_str(), nullptr);
    if (key == "steps") r.steps = static_cast<int64_t>(number);
    if (key == "ranks") r.ranks = static_cast<int>(number);
    if (key == "train_seconds") r.train_seconds = number;
    if (key == "eval_seconds") r.eval_seconds = number;
  }
}

// runtime.device as a torch::Device, or a ConfigError saying what this build accepts.
torch::Device RuntimeDevice(const std::string& name, const std::string& where) {
  try {
    const torch::Device device(name);
    if (device.is_cuda() && !torch::cuda::is_available()) {
      throw ConfigError(where + ": runtime.device '" + name +
                        "' needs a CUDA build of LibTorch and a GPU; this build " +
                        "has none, use 'cpu'");
    }
    return device;
  } catch (const c10::Error&) {
    throw ConfigError(where + ": runtime.device '" + name +
                      "' is not a device; accepted: cpu, cuda, cuda:N");
  }
}

// The metrics validation computes: the one of `metrics` (or, absent there, a default-option
// request) whose name is the monitor key's first component — validation stays as cheap as it can.
std::vector<MetricRequest> ValidationMetrics(const std::string& monitor,
                                             const std::vector<MetricRequest>& metrics) {
  const std::string name = monitor.substr(0, monitor.find('.'));
  for (const MetricRequest& m : metrics)
    if (m.name == name) return {m};
  return {MetricRequest{name}};
}

// A supervisor that reads extra outputs of the backbone (SupervisorNeeds::extra_outputs) is
// refused here, before the data and labels stages, when the variant's backbone lacks one.
void CheckExtraOutputs(const VariantPlan& v, const Registry& registry) {
  const ExperimentConfig& c = v.config;
  if (IsSolverVariant(c, registry)) return;
  const SupervisorNeeds needs =
      CreateObjective(registry, ObjectiveParts(c.supervisor(), v.tree))->Needs();
  if (needs.extra_outputs.empty()) return;
  const auto backbone =
      registry.Create<Backbone>(c.model().name(), c.model().options(), Where(v.tree, "model.name"));
  RequireExtraOutputs(*backbone,
                      "backbone/" + c.model().name(),
                      needs,
                      "variant " + v.name + " (" + Where(v.tree, "supervisor.name") + ")");
}

// Whether the variant's objective reads labels.
bool VariantNeedsLabels(const VariantPlan& v, const Registry& registry) {
  if (IsSolverVariant(v.config, registry)) return false;  // a solver reads no labels
  return NeedsLabels(
      CreateObjective(registry, ObjectiveParts(v.config.supervisor(), v.tree))->Needs());
}

// The plugins of a variant that read the ground truth: an oracle supervisor, and oracle segmenters
// of the label chain when the supervisor uses labels.
std::vector<std::string> OraclePlugins(const VariantPlan& v, const Registry& registry) {
  const ExperimentConfig& c = v.config;
  if (IsSolverVariant(c, registry)) return {};  // no supervisor, no labels are used
  const std::vector<ObjectivePart> parts = ObjectiveParts(c.supervisor(), v.tree);
  for (const ObjectivePart& part : parts)
    if (!registry.Has(Supervisor::kKind, part.name)) return {};
  std::vector<std::string> out = OracleParts(registry, parts);
  if (!VariantNeedsLabels(v, registry)) return out;
  for (const PluginRef& link : c.labels().chain()) {
    if (registry.Has(Segmenter::kKind, link.name()) &&
        registry.Find(Segmenter::kKind, link.name()).info.oracle)
      out.push_back("segmenter/" + link.name());
  }
  return out;
}

// What every variant's evaluation needs: the eval split opened, and its evaluation (the frames
// scored, windows, metrics, where images and predictions go) planned. Checked before training.
struct EvalPlan {
  DataSplit split;
  std::vector<const Scene*> scenes;
  EvalRequest request;  ///< its group is set by the caller
};

EvalPlan PlanEval(const VariantPlan& v, const fs::path& dir, const WindowOptions& eval_windows) {
  const ExperimentConfig& c = v.config;
  EvalPlan plan;
  EvalRequest& request = plan.request;
  request.window = eval_windows;
  request.label = v.name;
  for (const PluginRef& m : c.eval().metrics()) request.metrics.push_back({m.name(), m.options()});
  if (request.metrics.empty()) request.metrics = LoadToolDefaults().metrics;
  plan.split = OpenDataSplit(c.data(), c.eval().split());
  for (const auto& scene : plan.split.scenes) plan.scenes.push_back(scene.get());
  // SampleFrames(size, h) starts at t = h: a later first frame is a deeper "history" for the range.
  std::string note;
  request.frames = SplitEvalFrames(
      plan.split, eval_windows.history(), c.eval().first_frame(), c.eval().max_frames(), &note);
  if (!plan.split.eval_index.empty()) {
    TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": the frames of " << plan.split.eval_index
                      << " (" << request.frames.size() << ")"
                      << (note.empty() ? std::string() : "; " + note);
  }
  EvalOutputs& outputs = request.outputs;
  outputs.method_label = v.name;
  outputs.bev_dir = (dir / "bev").string();
  outputs.bev_frames = ParseEvalFrames(c.eval().bev_frames(),
                                       plan.scenes,
                                       eval_windows.history(),
                                       Where(v.tree, "eval.bev_frames") + ": eval.bev_frames");
  if (c.eval().bev_frames().empty() && !plan.scenes.empty() && c.eval().bev_auto() > 0) {
    // bev_auto of the evaluated frames of the first scene, spread evenly (both ends included).
    std::vector<EvalFrame> first;
    for (const EvalFrame& f : request.frames)
      if (f.scene == plan.scenes.front()) first.push_back(f);
    outputs.bev_frames = SpreadEvenly(first, c.eval().bev_auto());
  }
  if (c.eval().write_predictions()) outputs.predictions_dir = (dir / "predictions").string();
  return plan;
}

// Logs where images and predictions went and writes eval.json, eval.txt and DONE.
void FinishEval(const VariantPlan& v,
                const fs::path& dir,
                const EvalPlan& plan,
                EvalReport& report,
                std::chrono::steady_clock::time_point started,
                VariantResult& r) {
  const EvalOutputs& outputs = plan.request.outputs;
  if (!outputs.bev_frames.empty()) {
    TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": " << outputs.bev_frames.size()
                      << " bird's-eye image(s), ground truth beside prediction -> "
                      << (dir / "bev").generic_string() << "/";
  }
  if (!outputs.predictions_dir.empty()) {
    TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": predictions (dataset 'prediction') -> "
                      << outputs.predictions_dir << "/ (score with: teflow eval --data "
                      << outputs.predictions_dir << " --pred prediction)";
  }
  report.context.push_back({"data", plan.split.description});
  r.eval_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (const MetricValue& m : report.values) r.values[m.key] = m.value;
  WriteFileAtomically((dir / "eval.json").string(), report.ToJson());
  WriteFileAtomically((dir / "eval.txt").string(), report.ToText());
  TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": " << report.frames << " frames in "
                    << Number(r.eval_seconds) << " s -> " << (dir / "eval.json").generic_string();
  WriteFileAtomically((dir / "DONE").string(),
                      "steps " + std::to_string(r.steps) + "\nranks " + std::to_string(r.ranks) +
                          "\ntrain_seconds " + Number(r.train_seconds) + "\neval_seconds " +
                          Number(r.eval_seconds) + "\n" +
                          (r.weights.empty() ? std::string() : "weights " + r.weights + "\n"));
}

// The worker threads of a stage (segmenters, solvers): runtime.threads, or when that is 0 (all
// cores) the threads this process was given (cores / ranks under --nproc).
int StageThreads(const ExperimentConfig& c) {
  return c.runtime().threads() > 0 ? static_cast<int>(c.runtime().threads())
                                   : at::get_num_threads();
}

// An optimisation baseline: no labels, no targets, no training; the solver fits each evaluated
// window at test time (seeded by train.seed) and is scored like a backbone. In a data-parallel
// job every rank solves its share of the frames and rank 0 scores and writes.
void RunSolverVariant(const VariantPlan& v,
                      const Registry& registry,
                      const fs::path& dir,
                      ProcessGroup* group,
                      VariantResult& r) {
  const ExperimentConfig& c = v.config;
  auto solver =
      registry.Create<Solver>(c.model().name(), c.model().options(), Where(v.tree, "model.name"));
  const WindowOptions windows = WindowsForSolver(solver->Needs());
  EvalPlan plan = PlanEval(v, dir, windows);
  r.targets_note =
      "a solver (" + c.model().name() + ") has no supervision targets and no training stage";
  SolverContext context;
  context.threads = StageThreads(c);
  TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": solver/" << c.model().name() << " on "
                    << plan.request.frames.size() << " frame(s) of the " << c.eval().split()
                    << " split"
                    << (group ? ", shared by " + std::to_string(group->world_size()) + " ranks"
                              : std::string())
                    << " (no training stage)";
  const auto t0 = std::chrono::steady_clock::now();
  plan.request.group = group;
  EvalReport report =
      EvaluateSolver(*solver, context, static_cast<uint64_t>(c.train().seed()), plan.request);
  report.context.push_back({"solver", c.model().name()});
  if (group == nullptr || group->rank() == 0) FinishEval(v, dir, plan, report, t0, r);
}

// What training and --evaluate-only build alike for a backbone variant: the backbone (with the
// weights of `weights_file` when one is given, checked against the variant's model first) on
// runtime.device, the objective, and the windows they need together, in training and in
// evaluation.
struct VariantModel {
  std::shared_ptr<Backbone> backbone;
  std::vector<ObjectivePart> parts;
  std::shared_ptr<Supervisor> supervisor;
  WindowOptions windows, eval_windows;
};

VariantModel BuildVariantModel(const VariantPlan& v,
                               const Registry& registry,
                               const std::string& weights_file) {
  const ExperimentConfig& c = v.config;
  VariantModel m;
  m.backbone =
      registry.Create<Backbone>(c.model().name(), c.model().options(), Where(v.tree, "model.name"));
  if (!weights_file.empty()) {
    const ModelFile model_file(weights_file);
    if (const std::optional<ModelRecord>& record = model_file.record()) {
      const ConfigNode options =
          registry.Find("backbone", c.model().name()).resolve_options(c.model().options());
      if (record->name != c.model().name() || record->options.ToFlow() != options.ToFlow()) {
        throw ConfigError("--checkpoint " + weights_file + " is backbone/" + record->name + " " +
                          record->options.ToFlow() + "; variant " + v.name + " builds backbone/" +
                          c.model().name() + " " + options.ToFlow() +
                          ": choose the variant it was trained as (--only) or set its model "
                          "options");
      }
    }
    model_file.LoadWeightsInto(*m.backbone,
                               "backbone/" + c.model().name() + " of variant " + v.name);
  }
  m.parts = ObjectiveParts(c.supervisor(), v.tree);
  m.supervisor = CreateObjective(registry, m.parts);  // it shapes the windows, also in evaluation
  m.backbone->to(RuntimeDevice(c.runtime().device(), Where(v.tree, "runtime.device")));
  m.windows = WindowsFor(m.backbone->Needs(), m.supervisor->Needs());
  m.eval_windows = EvaluationWindows(m.windows);
  return m;
}

// Stage targets: the supervisor's targets and the labels against the ground truth, before
// training (rank 0 alone; the report says so on the others).
void TargetsStage(const VariantPlan& v,
                  const Registry& registry,
                  const fs::path& dir,
                  const VariantModel& model,
                  const std::vector<const Scene*>& train_scenes,
                  bool lead,
                  VariantResult& r) {
  const ExperimentConfig& c = v.config;
  if (!lead) {
    r.targets_note = "targets measured by rank 0";
  } else if (c.targets().enabled()) {
    TargetsRequest request;
    request.supervisor_name = DescribeObjective(model.parts);
    request.oracle = !OracleParts(registry, model.parts).empty();
    request.scenes = train_scenes;
    request.windows = model.windows;
    request.max_windows = c.targets().max_windows();
    request.moving_threshold = c.targets().moving_threshold();
    request.label = v.name;
    request.dir = dir.string();
    const TargetQuality quality = MeasureTargets(*model.supervisor, request);
    r.targets = quality.Values();
    r.targets_note = quality.note;
  } else {
    r.targets_note = "targets not measured (targets.enabled: false)";
  }
}

// The testing faults of teflow-run (--fault-kill-at-step, --fault-signal-at-step), alive for the
// training they are observers of.
struct TrainFaults {
  std::optional<KillAtStep> kill;  // SIGKILL after step N (the resume test)
  std::optional<KillAtStep> stop;  // SIGTERM during step N (the clean-stop test)
};

// The training job of a variant: its scenes, windows, options, output folder, the configuration
// a checkpoint must match, the validation split best.pt is chosen on (opened into
// `validation_split` when it is not the eval split) and the model record.
TrainJob MakeTrainJob(const VariantPlan& v,
                      const Registry& registry,
                      const fs::path& dir,
                      const RunOptions& options,
                      const VariantModel& model,
                      const std::vector<const Scene*>& train_scenes,
                      const EvalPlan& plan,
                      DataSplit& validation_split,
                      TrainFaults& faults) {
  const ExperimentConfig& c = v.config;
  TrainJob job;
  job.label = v.name;
  job.scenes = train_scenes;
  job.window = model.windows;
  job.train = c.train();
  job.output_dir = dir.string();
  job.resume = options.resume;
  if (options.fault_kill_at_step > 0)
    job.observers.push_back(&faults.kill.emplace(options.fault_kill_at_step));
  if (options.fault_signal_at_step > 0)
    job.observers.push_back(&faults.stop.emplace(options.fault_signal_at_step, SIGTERM));
  for (const char* section : {"data", "labels", "model", "supervisor", "train"}) {
    if (const ConfigNode* n = FindAtPath(v.tree, section))
      job.config_yaml += std::string(section) + ":\n" + n->ToYaml(2);
  }
  if (c.train().validation().every() > 0) {
    const std::string& chosen_on = c.train().validation().split();
    const DataSplit* validation = &plan.split;
    if (c.eval().split() != chosen_on) {
      validation_split = OpenDataSplit(c.data(), chosen_on);
      validation = &validation_split;
    }
    TEFLOW_LOG(kInfo) << "stage train: " << v.name << ": best.pt is chosen on the " << chosen_on
                      << " split: " << validation->description
                      << (chosen_on == c.eval().split() ? " (the scenes the report scores)" : "");
    for (const auto& scene : validation->scenes) job.validation_scenes.push_back(scene.get());
    job.validation_window = model.eval_windows;
    job.validation_metrics =
        ValidationMetrics(c.train().validation().monitor(), plan.request.metrics);
  }
  job.model.name = c.model().name();
  job.model.options =
      registry.Find("backbone", c.model().name()).resolve_options(c.model().options());
  job.group = options.group;
  return job;
}

// The one line of what training did.
void LogTrained(const std::string& name, const fs::path& dir, const TrainResult& trained) {
  TEFLOW_LOG(kInfo) << "stage train: " << name << ": " << trained.steps << " steps in "
                    << Number(trained.seconds) << " s, last epoch mean loss "
                    << Number(trained.last_loss)
                    << (trained.skipped_steps ? ", " + std::to_string(trained.skipped_steps) +
                                                    " non-finite steps skipped"
                                              : "")
                    << (trained.constant_steps
                            ? ", " + std::to_string(trained.constant_steps) +
                                  " steps without gradient (no term depended on the prediction)"
                            : "")
                    << "; curves in " << (dir / "loss.png").generic_string();
}

// The weights evaluated: best.pt (the lowest validation value, loaded into `backbone` here)
// unless eval.checkpoint is last or there is none; the text says which and why. Rank 0 chooses
// and loads (`lead`); the others get its weights by broadcast before the evaluation.
std::string ChooseWeights(const VariantPlan& v,
                          const fs::path& dir,
                          const TrainResult& trained,
                          bool lead,
                          Backbone& backbone) {
  const ExperimentConfig& c = v.config;
  std::string weights = "model.pt (after the last step)";
  if (c.eval().checkpoint() != EvalCheckpoint::kBest || !lead) return weights;
  if (!fs::exists(dir / "best.pt")) {
    TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": no best.pt (validation "
                      << (c.train().validation().every() > 0
                              ? "found no finite " + c.train().validation().monitor()
                              : std::string("is off"))
                      << "); evaluating the last weights";
    return weights;
  }
  ModelFile((dir / "best.pt").string()).LoadWeightsInto(backbone, "backbone/" + c.model().name());
  const std::string& chosen_on = c.train().validation().split();
  return "best.pt (step " + std::to_string(trained.best_step) + ", epoch " +
         std::to_string(trained.best_epoch + 1) + ", the lowest " +
         c.train().validation().monitor() + " " + Number(trained.best_value) + " on the " +
         chosen_on + " split" +
         (chosen_on == c.eval().split() ? ", the scenes scored here"
                                        : ", scenes apart from those scored here") +
         ")";
}

// Train the variant's backbone with its supervisor on the labelled train split, evaluate it on the
// eval split, and write model.pt, metrics logs, eval.json/eval.txt and DONE into `dir`.
void RunVariant(const VariantPlan& v,
                const Registry& registry,
                const fs::path& dir,
                const RunOptions& options,
                VariantResult& r) {
  const ExperimentConfig& c = v.config;
  ProcessGroup* const group = options.group;
  const bool lead = group == nullptr || group->rank() == 0;  // measures targets, evaluates, reports
  if (IsSolverVariant(c, registry)) {
    RunSolverVariant(v, registry, dir, group, r);
    return;
  }
  torch::manual_seed(static_cast<uint64_t>(c.train().seed()));
  const VariantModel model = BuildVariantModel(v, registry, "");
  const DataSplit train = OpenDataSplit(c.data(), "train");
  std::vector<std::unique_ptr<LabelledScene>> labelled;
  const std::vector<const Scene*> train_scenes =
      LabelledTrainScenes(c, train, labelled, NeedsLabels(model.supervisor->Needs()));
  TargetsStage(v, registry, dir, model, train_scenes, lead, r);
  // The eval split and the frames to draw are checked before training, not after it.
  EvalPlan plan = PlanEval(v, dir, model.eval_windows);

  DataSplit validation_split;
  TrainFaults faults;
  const TrainJob job =
      MakeTrainJob(v, registry, dir, options, model, train_scenes, plan, validation_split, faults);
  const TrainResult trained = Train(*model.backbone, *model.supervisor, job);
  r.steps = trained.steps;
  r.ranks = group ? group->world_size() : 1;
  r.train_seconds = trained.seconds;
  LogTrained(v.name, dir, trained);

  const std::string weights = ChooseWeights(v, dir, trained, lead, *model.backbone);
  TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": weights " << weights;
  // every rank evaluates rank 0's weights and batch-norm statistics on its share of the frames
  if (group) BroadcastFromRankZero(*model.backbone, *group);
  const auto t0 = std::chrono::steady_clock::now();
  plan.request.group = group;
  EvalReport report = EvaluateBackbone(*model.backbone, plan.request);
  report.context.push_back({"weights", weights});
  r.weights = weights;
  if (lead) FinishEval(v, dir, plan, report, t0, r);
}

// --evaluate-only --checkpoint FILE: the variant's backbone with FILE's weights, evaluated as the
// variant would be after training (the same windows, eval frames, metrics and outputs); no labels,
// targets or training (RunExperiment has refused a folder that holds a trained run).
void EvaluateCheckpointVariant(const VariantPlan& v,
                               const Registry& registry,
                               const fs::path& dir,
                               const std::string& file,
                               VariantResult& r) {
  const ExperimentConfig& c = v.config;
  if (IsSolverVariant(c, registry)) {
    throw ConfigError("--evaluate-only: variant " + v.name + " is solver/" + c.model().name() +
                      ", fitted per pair at test time; it has no model file to evaluate");
  }
  const VariantModel model = BuildVariantModel(v, registry, file);
  const std::shared_ptr<Backbone>& backbone = model.backbone;
  const WindowOptions& eval_windows = model.eval_windows;
  EvalPlan plan = PlanEval(v, dir, eval_windows);
  r.targets_note = "targets not measured (--evaluate-only)";
  TEFLOW_LOG(kInfo) << "stage eval: " << v.name << ": weights " << file
                    << " (--evaluate-only: no labels, no training)";
  const auto t0 = std::chrono::steady_clock::now();
  EvalReport report = EvaluateBackbone(*backbone, plan.request);
  report.context.push_back({"weights", file + " (--evaluate-only)"});
  r.weights = file + " (--evaluate-only)";
  WriteFileAtomically((dir / "evaluated_from.txt").string(), file + "\n");
  FinishEval(v, dir, plan, report, t0, r);
}

}  // namespace

namespace {

// --evaluate-only scores one model file as one variant, in one process, into a folder that holds no
// trained run of it (checked before the config stage writes into the folder).
void CheckEvaluateOnly(const ExperimentPlan& plan, const RunOptions& options) {
  if (plan.variants.size() != 1) {
    std::vector<std::string> names;
    for (const VariantPlan& v : plan.variants) names.push_back(v.name);
    throw ConfigError(
        "--evaluate-only scores one model file as one variant; choose it with --only (variants: " +
        JoinNames(names) + ")");
  }
  if (options.group) throw ConfigError("--evaluate-only runs in one process (no --nproc)");
  const fs::path dir = VariantDir(plan, plan.variants.front());
  if (fs::exists(dir / "checkpoint.pt") ||
      (fs::exists(dir / "DONE") && !fs::exists(dir / "evaluated_from.txt"))) {
    throw ConfigError("--evaluate-only: " + dir.generic_string() +
                      " holds a trained run of variant " + plan.variants.front().name +
                      "; it is kept. Write the evaluation elsewhere: --set runtime.output_dir=DIR");
  }
}

// Stage config (rank 0): each variant's resolved configuration into its folder, unless the variant
// finished earlier or continues from a checkpoint under the configuration it started with.
void ConfigStage(const ExperimentPlan& plan, const RunOptions& options) {
  for (const VariantPlan& v : plan.variants) {
    const fs::path dir = VariantDir(plan, v);
    if (options.resume && fs::exists(dir / "DONE")) {
      TEFLOW_LOG(kInfo) << "variant " << v.name << ": finished earlier (" << (dir / "DONE").string()
                        << "), skipped";
      continue;
    }
    if (options.resume && fs::exists(dir / "checkpoint.pt") && fs::exists(dir / "config.yaml")) {
      continue;  // the trainer checks the configuration against the checkpoint's
    }
    WriteFileAtomically((dir / "config.yaml").string(),
                        "# resolved configuration of variant " + v.name + " (profile " +
                            plan.profile + ")\n" + v.tree.ToYaml());
    TEFLOW_LOG(kInfo) << "stage config: " << v.name << " -> "
                      << (dir / "config.yaml").generic_string();
  }
}

// Stage data (rank 0): open (and for synthetic sources generate) the train and eval splits of every
// distinct data section, and, for a variant that trains here, the split best.pt is chosen on where
// that is another one (a select split without scenes is refused here, before the labels stage;
// solvers and --evaluate-only choose no best.pt and need none).
void DataStage(const ExperimentPlan& plan, const Registry& registry, bool evaluate_only) {
  std::vector<std::string> opened;
  for (const VariantPlan& v : plan.variants) {
    const ExperimentConfig& c = v.config;
    std::vector<std::string> splits = {"train", c.eval().split()};
    const bool trains = !evaluate_only && !IsSolverVariant(c, registry);
    if (trains && c.train().validation().every() > 0)
      splits.push_back(c.train().validation().split());
    const std::string data = FindAtPath(v.tree, "data") ? FindAtPath(v.tree, "data")->ToFlow() : "";
    for (const std::string& split : splits) {
      const std::string key = data + "|" + split;
      if (std::find(opened.begin(), opened.end(), key) != opened.end()) continue;
      opened.push_back(key);
      const DataSplit opened_split = OpenDataSplit(c.data(), split);
      TEFLOW_LOG(kInfo) << "stage data: " << opened_split.description << " <- "
                        << opened_split.location;
    }
  }
}

// Stage labels: the label chain over the train split of every distinct (data, chain), cached in
// label sidecars. In a data-parallel job every rank labels its share of the scenes (the same
// sequence of stages on every rank).
void LabelsStage(const ExperimentPlan& plan, const Registry& registry, ProcessGroup* group) {
  std::vector<std::string> labelled;
  for (const VariantPlan& v : plan.variants) {
    const ExperimentConfig& c = v.config;
    if (c.labels().chain().empty()) continue;
    if (!VariantNeedsLabels(v, registry)) {
      TEFLOW_LOG(kInfo) << "stage labels: " << v.name << ": skipped, "
                        << (IsSolverVariant(c, registry)
                                ? "solver/" + c.model().name() + " reads no labels"
                                : "its objective (" +
                                      DescribeObjective(ObjectiveParts(c.supervisor(), v.tree)) +
                                      ") uses no labels");
      continue;
    }
    const ConfigNode* data_node = FindAtPath(v.tree, "data");
    const ConfigNode* chain_node = FindAtPath(v.tree, "labels");
    const std::string key =
        (data_node ? data_node->ToFlow() : "") + "|" + (chain_node ? chain_node->ToFlow() : "");
    if (std::find(labelled.begin(), labelled.end(), key) != labelled.end()) continue;
    labelled.push_back(key);
    const DataSplit train = OpenDataSplit(c.data(), "train");
    const LabelStageReport r =
        RunLabelStage(train, c.labels().chain(), c.data().cache_dir(), StageThreads(c), group);
    TEFLOW_LOG(kInfo) << "stage labels: " << r.scenes << " train scene(s), " << r.labelled
                      << " labelled"
                      << (r.ranks > 1 ? " by " + std::to_string(r.ranks) + " ranks (" +
                                            std::to_string(r.labelled_here) + " by rank 0)"
                                      : std::string())
                      << ", " << r.cached << " from cache -> " << r.folder;
    for (const std::string& line : r.scene_lines) TEFLOW_LOG(kInfo) << "  " << line;
  }
}

// A variant that finished earlier (--resume): its row from its eval.json, targets.json and DONE.
void ReadFinishedVariant(const VariantPlan& v,
                         const Registry& registry,
                         const fs::path& dir,
                         VariantResult& r) {
  r.values =
      ReadMetricsJson(ReadFileText((dir / "eval.json").string()), (dir / "eval.json").string());
  if (fs::exists(dir / "targets.json"))
    r.targets = ReadTargetsJson((dir / "targets.json").string(), &r.targets_note);
  r.oracle = OraclePlugins(v, registry);
  ReadDone(dir / "DONE", r);
}

// Stages train, eval (and targets) of one variant in one process: a failure is logged and marks
// the variant failed, and the others still run.
void RunVariantKeepingOthers(const VariantPlan& v,
                             const Registry& registry,
                             const fs::path& dir,
                             const RunOptions& options,
                             VariantResult& r,
                             int& failures) {
  try {
    r.oracle = OraclePlugins(v, registry);
    if (!options.evaluate_checkpoint.empty()) {
      EvaluateCheckpointVariant(v, registry, dir, options.evaluate_checkpoint, r);
    } else {
      RunVariant(v, registry, dir, options, r);
    }
  } catch (const StopRequested&) {  // a signal stops the whole run, not just this variant
    throw;
  } catch (const c10::Error& e) {  // a LibTorch error inside a plugin: that variant fails
    r.status = "failed";
    ++failures;
    TEFLOW_LOG(kError) << "variant " << v.name
                       << " failed in LibTorch: " << e.what_without_backtrace();
  } catch (const std::exception& e) {  // teflow::Error and the rest
    r.status = "failed";
    ++failures;
    TEFLOW_LOG(kError) << "variant " << v.name << " failed: " << e.what();
  }
}

// What a person opens after the table: each variant's pictures, and the viewer command for the
// last variant with a trained model.
std::string WhereToLook(const ExperimentPlan& plan, const fs::path& root) {
  std::ostringstream out;
  out << "Each variant's folder " << root.generic_string()
      << "/<variant>/ has loss.png (every loss term and the validation curve), bev/ (ground truth "
         "beside the prediction, bird's-eye), eval.txt and targets.json.\n";
  // The `teflow` program beside this one, as the user can type it from here.
  std::error_code ec;
  fs::path tool = fs::read_symlink("/proc/self/exe", ec).parent_path() / "teflow";
  if (ec || !fs::exists(tool)) tool = "teflow";
  const fs::path relative = fs::relative(tool, fs::current_path(), ec);
  if (!ec && !relative.empty() && *relative.begin() != "..") tool = relative;
  for (auto v = plan.variants.rbegin(); v != plan.variants.rend(); ++v) {
    const fs::path dir = root / v->name;
    if (!fs::exists(dir / "best.pt")) continue;
    const std::string profile = " --profile " + plan.profile, variant = " --variant " + v->name;
    out << "See " << v->name << " in 3-D in the browser (docs/viewer.md; add this run's --set "
        << "flags to both):\n  " << tool.generic_string() << " predict --checkpoint "
        << (dir / "best.pt").generic_string() << " --experiment " << plan.file << profile << variant
        << " --out " << (dir / "pred").generic_string() << "\n  " << tool.generic_string()
        << " view --experiment " << plan.file << profile << variant << " --pred " << v->name << "="
        << (dir / "pred").generic_string() << " --frames 20 --out "
        << (dir / "view").generic_string() << " --serve\n";
    break;
  }
  return out.str();
}

// Stage report (rank 0): report.md, report.csv and report.json; the table printed.
int ReportStage(const ExperimentPlan& plan,
                const std::vector<VariantResult>& results,
                int failures,
                std::ostream& out) {
  const ExperimentReport report = BuildReport(plan, results);
  const fs::path root =
      fs::path(plan.variants.front().config.runtime().output_dir()) / plan.meta().name();
  WriteFileAtomically((root / "report.md").string(), report.markdown);
  WriteFileAtomically((root / "report.csv").string(), report.csv);
  WriteFileAtomically((root / "report.json").string(), report.json);
  out << "\n"
      << report.markdown << "\nReport: " << (root / "report.md").generic_string()
      << " (and report.csv, report.json)\n";
  out << WhereToLook(plan, root);
  if (failures > 0) {
    out << failures
        << " variant(s) failed; their rows have no numbers (see the log above). Re-run with "
           "--resume to retry only those.\n";
    return kRunError;
  }
  return kRunOk;
}

}  // namespace

int RunExperiment(const ExperimentPlan& plan,
                  const Registry& registry,
                  const RunOptions& options,
                  std::ostream& out) {
  if (options.dry_run) {
    PrintPlan(plan, registry, out);
    return kRunOk;
  }
  ProcessGroup* const group = options.group;
  const bool lead = group == nullptr || group->rank() == 0;
  const bool evaluate_only = !options.evaluate_checkpoint.empty();
  if (evaluate_only) CheckEvaluateOnly(plan, options);
  // Every variant's plugins resolve first: a misspelled name or a bad option fails fast.
  for (const VariantPlan& v : plan.variants) {
    ResolvePlugins(v, registry);
    CheckExtraOutputs(v, registry);
  }
  // Ranks other than 0 wait until rank 0 has written the configurations and the data (a rank 0
  // that fails ends the wait at once), then read the caches; all ranks share the labelling.
  if (lead) {
    ConfigStage(plan, options);
    DataStage(plan, registry, evaluate_only);
  }
  if (group) group->Barrier(kStageWait);  // configurations and data are ready
  if (!evaluate_only) LabelsStage(plan, registry, group);

  // Stages train, eval, report — per variant; one failure does not lose the others (in a
  // data-parallel job it ends the job: the other ranks are inside the same training).
  std::vector<VariantResult> results;
  int failures = 0;
  for (const VariantPlan& v : plan.variants) {
    const fs::path dir = VariantDir(plan, v);
    VariantResult r;
    r.name = v.name;
    r.paper = v.paper_withheld.empty() ? v.paper : ConfigNode::Map();
    r.paper_withheld = v.paper_withheld;
    if (options.resume && fs::exists(dir / "DONE") && fs::exists(dir / "eval.json")) {
      ReadFinishedVariant(v, registry, dir, r);
    } else if (group) {  // every rank starts the variant together; rank 0 may still be evaluating
      group->Barrier(kStageWait);
      r.oracle = OraclePlugins(v, registry);
      RunVariant(v, registry, dir, options, r);
    } else {
      RunVariantKeepingOthers(v, registry, dir, options, r, failures);
    }
    results.push_back(r);
  }
  return lead ? ReportStage(plan, results, failures, out) : kRunOk;
}

}  // namespace teflow
