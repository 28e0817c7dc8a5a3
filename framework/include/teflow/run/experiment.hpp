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
// for the active profile, then the command line's --set. The result is validated against
// the section structs below: unknown keys are rejected with the accepted keys and file:line:column.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/train/train_options.hpp"

namespace teflow {

/// A plugin named by an experiment: the kind comes from the section it is in.
struct TEFLOW_API PluginRef {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(ConfigNode, options) = ConfigNode::Map();
  template <class V>
  void Visit(V& v) {
    v.Field("name", name_, "registry name of the plugin (its kind is given by the section)");
    v.Field("options", options_, "the plugin's own options (see `teflow plugins --options KEY`)");
  }
  void Validate(OptionsCheck& c) const { c.Require(!name_.empty(), "name", "\"\"", "name is set"); }
};

/// A supervisor added to the objective (`supervisor.add` entries): its terms are scaled by
/// `weight` and logged as <name>.<term>.
struct TEFLOW_API SupervisorTerm {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(double, weight) = 1.0;
  TEFLOW_ARG(ConfigNode, options) = ConfigNode::Map();
  template <class V>
  void Visit(V& v) {
    v.Field("name", name_, "registry name of the supervisor (kind supervisor)");
    v.Field("weight", weight_, "multiplier of every term of this supervisor");
    v.Field(
        "options", options_, "the supervisor's own options (see `teflow plugins supervisor/NAME`)");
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
    v.Field("name", name_, "registry name of the supervisor (kind supervisor)");
    v.Field(
        "options", options_, "the supervisor's own options (see `teflow plugins supervisor/NAME`)");
    v.Field("add",
            add_,
            "more supervisors whose weighted terms are added: [{name, weight, options}, ...]");
  }
  void Validate(OptionsCheck& c) const { c.Require(!name_.empty(), "name", "\"\"", "name is set"); }
};

/// One column of the results table: a metric value key and its heading.
struct TEFLOW_API ReportColumn {
  TEFLOW_ARG(std::string, key) = "";    ///< e.g. "bucketed_epe.dynamic.mean"
  TEFLOW_ARG(std::string, label) = "";  ///< e.g. "Mean"
  template <class V>
  void Visit(V& v) {
    v.Field("key", key_, "metric result key, <metric>.<value>");
    v.Field("label", label_, "column heading");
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
    v.Field("name", name_, "short name; results go to runs/<name>/");
    v.Field("title", title_, "one line for reports");
    v.Field("paper_table", paper_table_, "LaTeX label of the paper table reproduced");
    v.Field("description", description_, "what the experiment shows");
    v.Field("reference_variant", reference_variant_, "variant the change column is relative to");
    v.Field("default_profile", default_profile_, "profile used without --profile");
    v.Field("columns", columns_, "results table columns (metric keys and headings)");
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
  TEFLOW_ARG(std::int64_t, frames_per_scene) = 40;
  TEFLOW_ARG(std::int64_t, seed) = 42069;
  template <class V>
  void Visit(V& v) {
    v.Field("source",
            source_,
            "synth:<preset> | h5:<OpenSceneFlow dataset root (train/, val/) or a folder of .h5 "
            "scenes> | "
            "kitti:<sequence folder>");
    v.Field("train", train_, "the train split's own source (same forms as source; \"\" = source)");
    v.Field("val", val_, "the val split's own source (same forms as source; \"\" = source)");
    v.Field("cache_dir", cache_dir_, "where generated scenes and labels are cached");
    v.Field("train_scenes", train_scenes_, "scenes used for training (synthetic: generated)");
    v.Field("val_scenes", val_scenes_, "scenes used for evaluation (synthetic: generated)");
    v.Field("val_first_scene",
            val_first_scene_,
            "synthetic: index of the first val scene; -1 = right after the train scenes (set it to "
            "compare "
            "runs with different train_scenes on the same val scenes)");
    v.Field("frames_per_scene", frames_per_scene_, "frames per synthetic scene (10 Hz)");
    v.Field("seed", seed_, "seed of the synthetic world");
  }
  void Validate(OptionsCheck& c) const;
};

struct TEFLOW_API LabelsSection {
  TEFLOW_ARG(std::vector<PluginRef>, chain) = {};
  template <class V>
  void Visit(V& v) {
    v.Field("chain", chain_, "segmenters run in order; each sees the labels of the earlier ones");
  }
};

struct TEFLOW_API EvalSection {
  TEFLOW_ARG(std::vector<PluginRef>, metrics) = {};
  TEFLOW_ARG(std::string, split) = "val";
  TEFLOW_ARG(std::string, checkpoint) = "best";
  TEFLOW_ARG(std::vector<std::string>, bev_frames) = {};
  TEFLOW_ARG(std::int64_t, bev_auto) = 2;
  TEFLOW_ARG(bool, write_predictions) = false;
  TEFLOW_ARG(std::int64_t, max_frames) = 0;
  TEFLOW_ARG(std::int64_t, first_frame) = 0;
  template <class V>
  void Visit(V& v) {
    v.Field("metrics", metrics_, "metric plugins, each accumulated over the whole split");
    v.Field("max_frames",
            max_frames_,
            "frames scored, spread evenly over the split, first and last included (0 = every "
            "target frame)");
    v.Field("first_frame",
            first_frame_,
            "first frame t scored in each scene, at least the model's history (rows with different "
            "histories "
            "then score the same frames)");
    v.Choice("split", split_, {"val", "train"}, "scenes evaluated");
    v.Choice("checkpoint",
             checkpoint_,
             {"best", "last"},
             "weights evaluated: best.pt of the validation (last when no validation ran) or the "
             "final model.pt");
    v.Field("bev_frames",
            bev_frames_,
            "frames drawn as bird's-eye images, ground truth beside prediction: 'SCENE:T'");
    v.Field("bev_auto",
            bev_auto_,
            "with bev_frames empty: this many frames spread over the first eval scene");
    v.Field("write_predictions",
            write_predictions_,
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
    v.Field(
        "enabled", enabled_, "measure the targets (targets.json, report columns) before training");
    v.Field("max_windows",
            max_windows_,
            "at most this many windows, whole scenes in order (0 = every window)");
    v.Field("moving_threshold",
            moving_threshold_,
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
    v.Field("threads", threads_, "intra-op threads of LibTorch (0 = all cores)");
    v.Field("device", device_, "cpu | cuda | cuda:N (a CUDA build of LibTorch is needed for cuda)");
    v.Field("output_dir", output_dir_, "artefacts go to <output_dir>/<experiment>/<variant>/");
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
    v.Field("experiment", experiment_, "name, title and the paper table");
    v.Field("data", data_, "scenes");
    v.Field("labels", labels_, "self-supervised label chain");
    v.Field("model", model_, "the backbone (kind backbone) or solver (kind solver)");
    v.Field("supervisor", supervisor_, "the training objective (kind supervisor)");
    v.Field("train", train_, "optimisation");
    v.Field("eval", eval_, "evaluation");
    v.Field(
        "targets", targets_, "target and label quality against the ground truth, before training");
    v.Field("runtime", runtime_, "threads, device, output folder");
    v.Field("plugin_dirs", plugin_dirs_, "extra folders searched for plugin libraries");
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
};

struct TEFLOW_API ExperimentPlan {
  std::string file;
  std::string profile;
  std::vector<std::string> profiles;  ///< every profile the file defines
  std::vector<VariantPlan> variants;  ///< in file order, filtered by --only
  const ExperimentMeta& meta() const { return variants.front().config.experiment(); }
};

struct TEFLOW_API ExperimentRequest {
  std::string profile;              ///< "" = the file's default_profile
  std::vector<Override> overrides;  ///< --set / --replace / --add-supervisor, applied last in order
  std::vector<std::string> only;    ///< variant names; empty = all
};

/// Load, resolve and validate every variant. Throws ConfigError with file:line:column for any
/// problem (unknown profile or variant names list the accepted ones).
TEFLOW_API ExperimentPlan LoadExperiment(const std::string& path,
                                         const ExperimentRequest& request = {});

}  // namespace teflow
