#include "teflow/run/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/suggest.hpp"

namespace teflow {

void ExperimentMeta::Validate(OptionsCheck& c) const {
  static const std::regex kName("[A-Za-z0-9_\\-]+");
  c.Require(std::regex_match(name_, kName),
            "name",
            "'" + name_ + "'",
            "name is letters, digits, '_' or '-' (it becomes a folder name)");
}

void SupervisorTerm::Validate(OptionsCheck& c) const {
  c.Require(!name_.empty(), "name", "\"\"", "name is set");
  TEFLOW_REQUIRE(c, std::isfinite(weight_) && weight_ >= 0, weight, "weight >= 0 and finite");
}

void DataSection::Validate(OptionsCheck& c) const {
  static const std::regex kSource("(synth|h5|kitti):.+");
  c.Require(std::regex_match(source_, kSource),
            "source",
            "'" + source_ + "'",
            "source is synth:<preset>, h5:<folder> or kitti:<folder>");
  c.Require(train_.empty() || std::regex_match(train_, kSource),
            "train",
            "'" + train_ + "'",
            "train is empty (= source), synth:<preset>, h5:<folder> or kitti:<folder>");
  c.Require(val_.empty() || std::regex_match(val_, kSource),
            "val",
            "'" + val_ + "'",
            "val is empty (= source), synth:<preset>, h5:<folder> or kitti:<folder>");
  TEFLOW_REQUIRE(c, train_scenes_ >= 0, train_scenes, "train_scenes >= 0");
  TEFLOW_REQUIRE(c, val_scenes_ >= 0, val_scenes, "val_scenes >= 0");
  TEFLOW_REQUIRE(
      c,
      val_first_scene_ == -1 || val_first_scene_ >= train_scenes_,
      val_first_scene,
      "val_first_scene is -1 (after the train scenes) or >= train_scenes (val must not reuse "
      "a train scene)");
  TEFLOW_REQUIRE(c, frames_per_scene_ >= 2, frames_per_scene, "frames_per_scene >= 2");
}

void EvalSection::Validate(OptionsCheck& c) const {
  static const std::regex kFrame("[^:]+:[0-9]+");
  for (const std::string& f : bev_frames_)
    c.Require(std::regex_match(f, kFrame),
              "bev_frames",
              "'" + f + "'",
              "each entry is SCENE:T, e.g. scene-0:12");
  TEFLOW_REQUIRE(c, bev_auto_ >= 0, bev_auto, "bev_auto >= 0 (0 = none)");
  TEFLOW_REQUIRE(c, max_frames_ >= 0, max_frames, "max_frames >= 0 (0 = every sample frame)");
  TEFLOW_REQUIRE(c, first_frame_ >= 0, first_frame, "first_frame >= 0");
}

void TargetsSection::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, max_windows_ >= 0, max_windows, "max_windows >= 0 (0 = every window)");
  TEFLOW_REQUIRE(c, moving_threshold_ >= 0, moving_threshold, "moving_threshold >= 0");
}

void RuntimeSection::Validate(OptionsCheck& c) const {
  static const std::regex kDevice("cpu|cuda(:[0-9]+)?");
  TEFLOW_REQUIRE(c, threads_ >= 0, threads, "threads >= 0 (0 = all cores)");
  c.Require(std::regex_match(device_, kDevice),
            "device",
            "'" + device_ + "'",
            "device is cpu, cuda or cuda:N");
  c.Require(!output_dir_.empty(), "output_dir", "''", "output_dir is not empty");
}

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kTopLevelKeys = {"experiment",
                                                "data",
                                                "labels",
                                                "model",
                                                "supervisor",
                                                "train",
                                                "eval",
                                                "targets",
                                                "runtime",
                                                "plugin_dirs",
                                                "profiles",
                                                "variants"};

ConfigNode Take(ConfigNode& root, const std::string& key) {
  ConfigNode out;
  if (const ConfigNode* n = root.Find(key)) out = *n;
  root.Erase(key);
  return out;
}

// Apply every entry of a map of dotted overrides ({train.lr: 1e-3, model: {options: {...}}}).
void ApplyDottedMap(ConfigNode& cfg, const ConfigNode& overrides) {
  for (const auto& [path, value] : overrides.entries()) {
    Override o;
    o.path = path;
    o.value = value;
    ApplyOverride(cfg, o);
  }
}

// The dotted override maps of profile `name` in the order they apply: a profile with
// `extends: OTHER` (another profile of the experiment, which may extend a third) is OTHER's
// overrides followed by its own, so `baselines: {extends: cpu, eval.max_frames: 8}` stays the cpu
// profile when that changes. `extends` itself is not an override; a circle is an error.
// `visited` receives the chain's names, `name` first.
std::vector<ConfigNode> ProfileChain(const ConfigNode& profiles,
                                     const std::string& name,
                                     const std::vector<std::string>& names,
                                     std::vector<std::string>& visited) {
  std::vector<ConfigNode> chain;
  for (std::string current = name; !current.empty();) {
    ConfigNode own = *profiles.Find(current);
    internal::RequireMap(own, "dotted overrides");
    visited.push_back(current);
    std::string base;
    if (const ConfigNode* extends = own.Find("extends")) {
      const std::string at = extends->where().ToString() + ": profiles." + current + ".extends";
      if (!extends->IsScalar()) {
        throw ConfigError(at + ": the name of another profile; profiles: " + JoinNames(names));
      }
      base = extends->AsString();
      if (profiles.Find(base) == nullptr) {
        throw ConfigError(at + " = '" + base + "': not a profile of this experiment" +
                          DidYouMean(base, names) + "; profiles: " + JoinNames(names));
      }
      if (std::find(visited.begin(), visited.end(), base) != visited.end()) {
        throw ConfigError(at + " = '" + base + "': the profiles extend each other in a circle (" +
                          JoinNames(visited) + ", " + base + ")");
      }
      own.Erase("extends");
    }
    chain.insert(chain.begin(), std::move(own));
    current = base;
  }
  return chain;
}

// The parts of a configuration a paper number belongs to: the model plugin, the whole objective
// (supervisor, its options, added supervisors), the label chain and the kind of data.
std::string Aspect(const ConfigNode& cfg, const std::string& aspect) {
  const auto flow = [&](const std::string& path) {
    const ConfigNode* n = FindAtPath(cfg, path);
    return n ? n->ToFlow() : std::string("null");
  };
  if (aspect == "model") return flow("model.name");
  if (aspect == "supervisor") return flow("supervisor");
  if (aspect == "labels") return flow("labels.chain");
  const ConfigNode* source = FindAtPath(cfg, "data.source");
  const std::string text = source && source->IsScalar() ? source->text() : "";
  return text.substr(0, text.find(':'));
}

// Which of those the command line changed, as a sentence for the report ("" when none).
std::string ChangedMethod(const ConfigNode& as_defined, const ConfigNode& resolved) {
  std::vector<std::string> changed;
  for (const char* aspect : {"model", "supervisor", "labels", "data kind"}) {
    if (Aspect(as_defined, aspect) != Aspect(resolved, aspect)) changed.push_back(aspect);
  }
  if (changed.empty()) return "";
  std::string list = changed.back();
  if (changed.size() > 1) {
    changed.pop_back();
    list = JoinNames(changed, ", ") + " and " + list;
  }
  return "the command line changed its " + list +
         ", so the paper's numbers belong to another configuration";
}

}  // namespace

ExperimentPlan LoadExperiment(const std::string& path, const ExperimentRequest& request) {
  ConfigNode root = LoadConfigFile(path);
  internal::RejectUnknownKeys(root, kTopLevelKeys, "top-level sections");
  ConfigNode profiles = Take(root, "profiles");
  ConfigNode variants = Take(root, "variants");
  internal::RequireMap(profiles, "profiles (name: {dotted.key: value})");
  internal::RequireMap(variants, "variants (name: {description, set, paper})");

  // The experiment's name defaults to the file's stem.
  if (!FindAtPath(root, "experiment.name")) {
    SetAtPath(root,
              "experiment.name",
              ConfigNode::Scalar(fs::path(path).stem().string()),
              SourceLocation{path, 0, 0});
  }
  root.SetPaths();

  ExperimentPlan plan;
  plan.file = path;
  plan.profiles = profiles.Keys();
  std::string profile = request.profile;
  if (profile.empty()) {
    const ConfigNode* d = FindAtPath(root, "experiment.default_profile");
    profile = d ? d->AsString() : ExperimentMeta().default_profile();
  }
  const ConfigNode* profile_overrides = profiles.Find(profile);
  if (!profile_overrides && !(plan.profiles.empty() && request.profile.empty())) {
    throw ConfigError(path + ": profile '" + profile + "' is not defined" +
                      DidYouMean(profile, plan.profiles) +
                      "; profiles in this experiment: " + JoinNames(plan.profiles));
  }
  const std::vector<ConfigNode> profile_chain =
      profile_overrides ? ProfileChain(profiles, profile, plan.profiles, plan.profile_chain)
                        : std::vector<ConfigNode>{};
  if (plan.profile_chain.empty()) plan.profile_chain = {profile};
  plan.profile = profile;

  // No variants: the experiment itself is the only row. A variant set to null (`big: null` in a
  // file that extends another) is dropped.
  std::vector<ConfigNode::MapEntry> rows;
  for (const auto& row : variants.entries())
    if (!row.second.IsNull()) rows.push_back(row);
  if (rows.empty()) rows.emplace_back("default", ConfigNode::Map());
  std::vector<std::string> names;
  for (const auto& row : rows) names.push_back(row.first);
  for (const std::string& wanted : request.only) {
    if (std::find(names.begin(), names.end(), wanted) == names.end()) {
      throw ConfigError("--only " + wanted + ": " + path + " has no variant '" + wanted + "'" +
                        DidYouMean(wanted, names) + "; variants: " + JoinNames(names));
    }
  }

  static const std::regex kVariantName("[A-Za-z0-9_\\-]+");
  for (const auto& [name, spec] : rows) {
    if (!request.only.empty() &&
        std::find(request.only.begin(), request.only.end(), name) == request.only.end()) {
      continue;
    }
    if (!std::regex_match(name, kVariantName)) {
      throw ConfigError(
          spec.where().ToString() + ": variants." + name +
          ": a variant name is letters, digits, '_' or '-' (it becomes a folder name)");
    }
    internal::RequireMap(spec, "variant keys");
    internal::RejectUnknownKeys(
        spec, {"description", "extends", "replace", "set", "profiles", "paper"}, "variant keys");
    VariantPlan variant;
    variant.name = name;
    if (const ConfigNode* d = spec.Find("description")) variant.description = d->AsString();

    ConfigNode cfg = root;
    for (const ConfigNode& overrides : profile_chain) ApplyDottedMap(cfg, overrides);
    if (const ConfigNode* extends = spec.Find("extends")) {
      // Fragments deep-merged into this variant alone (e.g. base/teflow_released.yaml), relative to
      // the experiment file like its own extends.
      const std::vector<ConfigNode> files =
          extends->IsSequence() ? extends->items() : std::vector<ConfigNode>{*extends};
      for (const ConfigNode& file : files) {
        if (!file.IsScalar()) {
          throw ConfigError(file.where().ToString() + ": variants." + name +
                            ".extends: each entry is a file path");
        }
        const fs::path fragment = fs::path(path).parent_path() / file.AsString();
        if (!fs::exists(fragment)) {
          throw ConfigError(file.where().ToString() + ": variants." + name +
                            ".extends: " + fragment.generic_string() +
                            " does not exist (paths are relative to " + path + ")");
        }
        cfg = DeepMerge(cfg, LoadConfigFile(fragment.string()));
      }
      cfg.SetPaths();
    }
    if (const ConfigNode* replace = spec.Find("replace")) {
      internal::RequireMap(*replace, "dotted paths and their new values");
      for (const auto& [dotted, value] : replace->entries())
        SetAtPath(cfg, dotted, value, value.where());
      cfg.SetPaths();
    }
    if (const ConfigNode* set = spec.Find("set")) {
      internal::RequireMap(*set, "dotted overrides");
      ApplyDottedMap(cfg, *set);
    }
    if (const ConfigNode* per_profile = spec.Find("profiles")) {
      internal::RequireMap(*per_profile, "profiles (name: {dotted.key: value})");
      for (const std::string& p : per_profile->Keys()) {
        if (profiles.Find(p) == nullptr) {
          throw ConfigError(per_profile->Find(p)->where().ToString() + ": variants." + name +
                            ".profiles." + p + ": not a profile of this experiment" +
                            DidYouMean(p, plan.profiles) +
                            "; profiles: " + JoinNames(plan.profiles));
        }
      }
      if (const ConfigNode* mine = per_profile->Find(profile)) {
        internal::RequireMap(*mine, "dotted overrides");
        ApplyDottedMap(cfg, *mine);
      }
    }
    const ConfigNode as_defined = cfg;
    for (const Override& o : request.overrides) ApplyOverride(cfg, o);
    cfg.SetPaths();
    variant.config = OptionsFromConfig<ExperimentConfig>(cfg);
    variant.tree = cfg;

    if (const ConfigNode* paper = spec.Find("paper")) {
      internal::RequireMap(*paper, "paper numbers (column key: value)");
      std::vector<std::string> columns;
      for (const ReportColumn& c : variant.config.experiment().columns())
        columns.push_back(c.key());
      internal::RejectUnknownKeys(*paper, columns, "columns (experiment.columns keys)");
      for (const auto& entry : paper->entries()) entry.second.AsDouble();  // numbers only
      variant.paper = *paper;
      variant.paper_withheld = ChangedMethod(as_defined, cfg);
    }
    plan.variants.push_back(std::move(variant));
  }

  const std::string& reference = plan.variants.front().config.experiment().reference_variant();
  if (!reference.empty() && std::find(names.begin(), names.end(), reference) == names.end()) {
    const ConfigNode* where = FindAtPath(root, "experiment.reference_variant");
    throw ConfigError((where ? where->Context() : path) + " = '" + reference + "': not a variant" +
                      DidYouMean(reference, names) + "; variants: " + JoinNames(names));
  }
  return plan;
}

}  // namespace teflow
