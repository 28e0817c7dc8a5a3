// teflow/run/experiment.hpp — an experiment YAML resolved into one plan per variant.
//
// File structure (docs/experiments.md has the full reference):
//   extends:   [base/...yaml]        deep-merged first, in order
//   experiment: {name, title, paper_table, description, reference_variant, columns,
//   default_profile} data, labels, model, supervisor, train, eval, runtime, plugin_dirs   the
//   pipeline profiles:  {smoke: {dotted.path: value, ...}, cpu: {...}, paper: {...}} variants:
//   {name: {description, replace: {dotted.path: value}, set: {dotted.path: value},
//                      profiles: {smoke: {dotted.path: value}, ...}, paper: {column: number}}}
//
// Resolution order for each variant (later wins): the file with its bases, the profile's
// overrides, the variant's `replace` (the node at each path is replaced, not merged: e.g. another
// supervisor with only its own options), its `set` (maps are deep-merged), its `profiles` entry
// for the active profile, then the command line's --set. The model's size for the profile, which
// its plugin declares, lies under all of these (teflow/run/model_sizes.hpp). The result is
// validated against the section structs below: unknown keys are rejected with the accepted keys and
// file:line:column.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_ref.hpp"
#include "teflow/train/train_options.hpp"

namespace teflow {

/// A supervisor added to the objective (`supervisor.add` entries): its terms are scaled by
/// `weight` and logged as <name>.<term>.
struct TEFLOW_API SupervisorTerm {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(double, weight) = 1.0;
  TEFLOW_ARG(ConfigNode, options) = ConfigNode::Map();
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, name, "registry name of the supervisor (kind supervisor)");
    TEFLOW_FIELD(v, weight, "multiplier of every term of this supervisor");
    TEFLOW_FIELD(v, options, "the supervisor's own options (see `teflow plugins supervisor/NAME`)");
  }
  void Validate(OptionsCheck& c) const;
};

/// The training objective: a supervisor plugin, plus any number of supervisors added to it (e.g. a
/// regulariser beside TeFlow). With `add` empty the objective is the supervisor itself; otherwise
/// the framework's composition (train/objective.hpp): every part's terms, prefixed with its name,
/// each part's weight applied, their needs merged.
struct TEFLOW_API SupervisorSection {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(ConfigNode, options) = ConfigNode::Map();
  TEFLOW_ARG(std::vector<SupervisorTerm>, add) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, name, "registry name of the supervisor (kind supervisor)");
    TEFLOW_FIELD(v, options, "the supervisor's own options (see `teflow plugins supervisor/NAME`)");
    TEFLOW_FIELD(
        v, add, "more supervisors whose weighted terms are added: [{name, weight, options}, ...]");
  }
  void Validate(OptionsCheck& c) const { c.Require(!name_.empty(), "name", "\"\"", "name is set"); }
};

/// One column of the results table: a metric value key and its heading.
struct TEFLOW_API ReportColumn {
  TEFLOW_ARG(std::string, key) = "";    ///< e.g. "bucketed_epe.dynamic.mean"
  TEFLOW_ARG(std::string, label) = "";  ///< e.g. "Mean"
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, key, "metric result key, <metric>.<value>");
    TEFLOW_FIELD(v, label, "column heading");
  }
  void Validate(OptionsCheck& c) const { c.Require(!key_.empty(), "key", "\"\"", "key is set"); }
};

struct TEFLOW_API ExperimentMeta {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(std::string, title) = "";
  TEFLOW_ARG(std::string, paper_table) = "";  ///< LaTeX label of the table it reproduces
  TEFLOW_ARG(std::string, description) = "";
  TEFLOW_ARG(std::string, reference_variant) = "";  ///< row the "change" column is relative to
  TEFLOW_ARG(std::string, default_profile) = "cpu";
  TEFLOW_ARG(std::vector<ReportColumn>, columns) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, name, "short name; results go to runs/<name>/");
    TEFLOW_FIELD(v, title, "one line for reports");
    TEFLOW_FIELD(v, paper_table, "LaTeX label of the paper table reproduced");
    TEFLOW_FIELD(v, description, "what the experiment shows");
    TEFLOW_FIELD(v, reference_variant, "variant the change column is relative to");
    TEFLOW_FIELD(v, default_profile, "profile used without --profile");
    TEFLOW_FIELD(v, columns, "results table columns (metric keys and headings)");
  }
  void Validate(OptionsCheck& c) const;
};

struct TEFLOW_API DataSection {
  TEFLOW_ARG(std::string, source) = "synth:cpu";
  TEFLOW_ARG(std::string, train) = "";
  TEFLOW_ARG(std::string, val) = "";
  TEFLOW_ARG(std::string, cache_dir) = "cache";
  TEFLOW_ARG(std::int64_t, train_scenes) = 8;
  TEFLOW_ARG(std::int64_t, val_scenes) = 2;
  TEFLOW_ARG(std::int64_t, val_first_scene) = -1;
  TEFLOW_ARG(std::int64_t, select_scenes) = 0;
  TEFLOW_ARG(std::string, select) = "";
  TEFLOW_ARG(std::int64_t, frames_per_scene) = 40;
  TEFLOW_ARG(std::int64_t, seed) = 42069;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(
        v,
        source,
        "synth:<preset> | h5:<OpenSceneFlow dataset root (train/, val/) or a folder of .h5 "
        "scenes> | "
        "kitti:<sequence folder>");
    TEFLOW_FIELD(v, train, "the train split's own source (same forms as source; \"\" = source)");
    TEFLOW_FIELD(v, val, "the val split's own source (same forms as source; \"\" = source)");
    TEFLOW_FIELD(v, cache_dir, "where generated scenes and labels are cached");
    TEFLOW_FIELD(v, train_scenes, "scenes used for training (synthetic: generated)");
    TEFLOW_FIELD(v, val_scenes, "scenes used for evaluation (synthetic: generated)");
    TEFLOW_FIELD(
        v,
        val_first_scene,
        "synthetic: index of the first val scene; -1 = right after the train scenes (set it to "
        "compare "
        "runs with different train_scenes on the same val scenes)");
    TEFLOW_FIELD(v,
                 select_scenes,
                 "synthetic: scenes of the select split (train.validation.split: select), "
                 "generated right after the val scenes");
    TEFLOW_FIELD(
        v,
        select,
        "the select split's own source (same forms as source; an h5 folder of scenes; \"\" "
        "= synthetic data.select_scenes)");
    TEFLOW_FIELD(v, frames_per_scene, "frames per synthetic scene (10 Hz)");
    TEFLOW_FIELD(v, seed, "seed of the synthetic world");
  }
  void Validate(OptionsCheck& c) const;
};

struct TEFLOW_API LabelsSection {
  TEFLOW_ARG(std::vector<PluginRef>, chain) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, chain, "segmenters run in order; each sees the labels of the earlier ones");
  }
};

/// The weights a variant is evaluated with: best.pt of the validation, or the final model.pt.
enum class EvalCheckpoint { kBest, kLast };
TEFLOW_ENUM_NAMES(EvalCheckpoint, {EvalCheckpoint::kBest, "best"}, {EvalCheckpoint::kLast, "last"})

struct TEFLOW_API EvalSection {
  TEFLOW_ARG(std::vector<PluginRef>, metrics) = {};
  TEFLOW_ARG(std::string, split) = "val";
  TEFLOW_ARG(EvalCheckpoint, checkpoint) = EvalCheckpoint::kBest;
  TEFLOW_ARG(std::vector<std::string>, bev_frames) = {};
  TEFLOW_ARG(std::int64_t, bev_auto) = 2;
  TEFLOW_ARG(bool, write_predictions) = false;
  TEFLOW_ARG(std::int64_t, max_frames) = 0;
  TEFLOW_ARG(std::int64_t, first_frame) = 0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, metrics, "metric plugins, each accumulated over the whole split");
    TEFLOW_FIELD(v,
                 max_frames,
                 "frames scored, spread evenly over the split, first and last included (0 = every "
                 "sample frame)");
    TEFLOW_FIELD(
        v,
        first_frame,
        "first frame t scored in each scene, at least the model's history (rows with different "
        "histories "
        "then score the same frames)");
    v.Choice("split", split_, {"val", "train"}, "scenes evaluated");
    TEFLOW_ENUM(v,
                checkpoint,
                "weights evaluated: best.pt of the validation (last when no validation ran) or the "
                "final model.pt");
    TEFLOW_FIELD(v,
                 bev_frames,
                 "frames drawn as bird's-eye images, ground truth beside prediction: 'SCENE:T'");
    TEFLOW_FIELD(
        v, bev_auto, "with bev_frames empty: this many frames spread over the first eval scene");
    TEFLOW_FIELD(
        v,
        write_predictions,
        "write predictions/<scene>.h5 in OpenSceneFlow's layout (dataset 'prediction'), scored "
        "by teflow eval");
  }
  void Validate(OptionsCheck& c) const;
};

/// Target quality (teflow/eval/target_quality.hpp): the supervisor's targets and the labels against
/// the ground truth over the train split, before training (internal candidate = zero prediction).
struct TEFLOW_API TargetsSection {
  TEFLOW_ARG(bool, enabled) = true;
  TEFLOW_ARG(std::int64_t, max_windows) = 0;
  TEFLOW_ARG(double, moving_threshold) = 0.1;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, enabled, "measure the targets (targets.json, report columns) before training");
    TEFLOW_FIELD(
        v, max_windows, "at most this many windows, whole scenes in order (0 = every window)");
    TEFLOW_FIELD(
        v,
        moving_threshold,
        "m/frame: clusters slower in the ground truth are counted as not moving, not as target "
        "errors");
  }
  void Validate(OptionsCheck& c) const;
};

struct TEFLOW_API RuntimeSection {
  TEFLOW_ARG(std::int64_t, threads) = 0;
  TEFLOW_ARG(std::string, device) = "cpu";
  TEFLOW_ARG(std::string, output_dir) = "runs";
  TEFLOW_ARG(std::string, log_level) = "info";
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, threads, "intra-op threads of LibTorch (0 = all cores)");
    TEFLOW_FIELD(v, device, "cpu | cuda | cuda:N (a CUDA build of LibTorch is needed for cuda)");
    TEFLOW_FIELD(v, output_dir, "artefacts go to <output_dir>/<experiment>/<variant>/");
    v.Choice("log_level", log_level_, {"debug", "info", "warn", "error"}, "log verbosity");
  }
  void Validate(OptionsCheck& c) const;
};

/// The whole pipeline of one variant, validated.
struct TEFLOW_API ExperimentConfig {
  TEFLOW_ARG(ExperimentMeta, experiment) = {};
  TEFLOW_ARG(DataSection, data) = {};
  TEFLOW_ARG(LabelsSection, labels) = {};
  TEFLOW_ARG(PluginRef, model) = {};
  TEFLOW_ARG(SupervisorSection, supervisor) = {};
  TEFLOW_ARG(TrainSection, train) = {};
  TEFLOW_ARG(EvalSection, eval) = {};
  TEFLOW_ARG(TargetsSection, targets) = {};
  TEFLOW_ARG(RuntimeSection, runtime) = {};
  TEFLOW_ARG(std::vector<std::string>, plugin_dirs) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, experiment, "name, title and the paper table");
    TEFLOW_FIELD(v, data, "scenes");
    TEFLOW_FIELD(v, labels, "self-supervised label chain");
    TEFLOW_FIELD(v, model, "the backbone (kind backbone) or solver (kind solver)");
    TEFLOW_FIELD(v, supervisor, "the training objective (kind supervisor)");
    TEFLOW_FIELD(v, train, "optimisation");
    TEFLOW_FIELD(v, eval, "evaluation");
    TEFLOW_FIELD(v, targets, "target and label quality against the ground truth, before training");
    TEFLOW_FIELD(v, runtime, "threads, device, output folder");
    TEFLOW_FIELD(v, plugin_dirs, "extra folders searched for plugin libraries");
  }
};

/// One row of the experiment: a resolved, validated configuration.
struct TEFLOW_API VariantPlan {
  std::string name;
  std::string description;
  ConfigNode tree;          ///< the resolved YAML (for saving and printing)
  ExperimentConfig config;  ///< the same, validated into structs
  ConfigNode paper;         ///< map column key -> paper number (may be empty)
  /// Why the paper's numbers are withheld from this row (the command line changed its model,
  /// supervisor, labels or kind of data, so they belong to another configuration); empty if not,
  /// and always for a row without paper numbers.
  std::string paper_withheld;
  /// Whether SizeModels (teflow/run/model_sizes.hpp) has given the model its profile's size, and
  /// which profile's size that was ("" = the plugin declares none of the chain: its defaults).
  bool sized = false;
  std::string model_size;
};

struct TEFLOW_API ExperimentPlan {
  std::string file;
  std::string profile;
  std::vector<std::string> profiles;  ///< every profile the file defines
  /// `profile`, then the profile it extends, and so on (just `profile` when it extends none): the
  /// order in which SizeModels looks for a model size.
  std::vector<std::string> profile_chain;
  std::vector<VariantPlan> variants;  ///< in file order, filtered by --only
  const ExperimentMeta& meta() const { return variants.front().config.experiment(); }
};

struct TEFLOW_API ExperimentRequest {
  std::string profile;              ///< "" = the file's default_profile
  std::vector<Override> overrides;  ///< --set / --replace / --add-supervisor, applied last in order
  std::vector<std::string> only;    ///< variant names; empty = all
};

/// Load, resolve and validate every variant. Throws ConfigError with file:line:column for any
/// problem (unknown profile or variant names list the accepted ones). The models are not sized
/// yet: load the plugins, then call SizeModels (teflow/run/model_sizes.hpp).
TEFLOW_API ExperimentPlan LoadExperiment(const std::string& path,
                                         const ExperimentRequest& request = {});

}  // namespace teflow
