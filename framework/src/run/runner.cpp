#include "teflow/run/runner.hpp"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_stage.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

struct PluginSlot {
  std::vector<std::string> kinds;  // accepted kinds, first is the default
  std::string yaml_path;
  const PluginRef* ref;
};

std::vector<PluginSlot> Slots(const ExperimentConfig& c) {
  std::vector<PluginSlot> slots;
  for (std::size_t i = 0; i < c.labels().chain().size(); ++i)
    slots.push_back({{"segmenter"}, "labels.chain[" + std::to_string(i) + "]", &c.labels().chain()[i]});
  slots.push_back({{"backbone", "solver"}, "model", &c.model()});
  slots.push_back({{"supervisor"}, "supervisor", &c.supervisor()});
  for (std::size_t i = 0; i < c.eval().metrics().size(); ++i)
    slots.push_back({{"metric"}, "eval.metrics[" + std::to_string(i) + "]", &c.eval().metrics()[i]});
  return slots;
}

std::string Where(const ConfigNode& tree, const std::string& path) {
  const ConfigNode* n = FindAtPath(tree, path);
  return n ? n->where().ToString() : "<default>";
}

fs::path VariantDir(const ExperimentPlan& plan, const VariantPlan& v) {
  return fs::path(v.config.runtime().output_dir()) / plan.meta().name() / v.name;
}

std::string Indent(const std::string& text, int spaces) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) out += std::string(static_cast<std::size_t>(spaces), ' ') + line + "\n";
  return out;
}

std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::vector<ResolvedPlugin> ResolvePlugins(const VariantPlan& variant, const Registry& registry) {
  std::vector<ResolvedPlugin> out;
  for (const PluginSlot& slot : Slots(variant.config)) {
    if (slot.ref->name().empty()) continue;
    ResolvedPlugin r;
    r.yaml_path = slot.yaml_path;
    r.name = slot.ref->name();
    r.where = Where(variant.tree, slot.yaml_path + ".name");
    r.options = slot.ref->options();
    for (const std::string& kind : slot.kinds) {
      if (registry.Has(kind, r.name)) {
        r.kind = kind;
        r.built = true;
        r.options = registry.Find(kind, r.name).resolve_options(slot.ref->options());
        break;
      }
    }
    if (!r.built) {
      for (const std::string& kind : slot.kinds) {
        const std::string note = PlannedPluginNote(kind, r.name);
        if (!note.empty()) {
          r.kind = kind;
          r.note = note;
          break;
        }
      }
    }
    if (!r.built && r.note.empty()) {
      // Unknown everywhere: the registry's message lists what exists and suggests a name.
      registry.Find(slot.kinds.front(), r.name, r.where + ": " + slot.yaml_path + ".name");
    }
    out.push_back(std::move(r));
  }
  return out;
}

void PrintPlan(const ExperimentPlan& plan, const Registry& registry, std::ostream& out) {
  const ExperimentMeta& meta = plan.meta();
  out << "Experiment " << meta.name();
  if (!meta.title().empty()) out << ": " << meta.title();
  out << "\n  file     " << plan.file << "\n  profile  " << plan.profile;
  if (!plan.profiles.empty()) out << "   (profiles: " << JoinNames(plan.profiles) << ")";
  if (!meta.paper_table().empty()) out << "\n  paper    table " << meta.paper_table();
  std::vector<std::string> names;
  for (const VariantPlan& v : plan.variants) names.push_back(v.name);
  out << "\n  variants " << plan.variants.size() << ": " << JoinNames(names) << "\n";

  for (std::size_t i = 0; i < plan.variants.size(); ++i) {
    const VariantPlan& v = plan.variants[i];
    const ExperimentConfig& c = v.config;
    out << "\n== variant " << (i + 1) << "/" << plan.variants.size() << ": " << v.name << " ==\n";
    if (!v.description.empty()) out << "  " << v.description << "\n";
    out << "  output      " << VariantDir(plan, v).generic_string() << "/\n";
    const DataSection& d = c.data();
    out << "  data        " << d.source() << " (" << d.train_scenes() << " train + " << d.val_scenes()
        << " val scenes x " << d.frames_per_scene() << " frames, seed " << d.seed() << ", cache "
        << d.cache_dir() << "/)\n";
    const TrainSection& t = c.train();
    out << "  train       " << t.epochs() << " epochs, batch " << t.batch_size() << ", " << t.optimizer()
        << " lr " << Number(t.lr());
    if (t.scheduler().name() == "step")
      out << ", step lr x" << Number(t.scheduler().gamma()) << " every " << t.scheduler().step_size()
          << " epochs";
    out << ", grad clip " << Number(t.grad_clip()) << ", seed " << t.seed();
    if (t.max_steps() > 0) out << ", at most " << t.max_steps() << " steps";
    out << "\n  eval        split " << c.eval().split() << "\n";
    out << "  runtime     threads " << c.runtime().threads()
        << (c.runtime().threads() == 0 ? " (all cores)" : "") << ", device " << c.runtime().device()
        << "\n";
    if (v.paper.size() > 0) {
      out << "  paper      ";
      for (const ReportColumn& col : c.experiment().columns()) {
        if (const ConfigNode* p = v.paper.Find(col.key()))
          out << " " << (col.label().empty() ? col.key() : col.label()) << " " << p->text();
      }
      out << "\n";
    }
    out << "  plugins\n";
    for (const ResolvedPlugin& p : ResolvePlugins(v, registry)) {
      out << "    " << std::left << std::setw(28) << (p.kind + "/" + p.name) << std::setw(20) << p.yaml_path;
      if (p.built) {
        out << "built\n      options (resolved):\n" << Indent(p.options.ToYaml(), 8);
      } else {
        out << "NOT BUILT YET: " << p.note << "\n";
        out << "      options (as written; validated once the plugin is built):\n"
            << Indent(p.options.ToYaml(), 8);
      }
    }
  }
}

int RunExperiment(const ExperimentPlan& plan, const Registry& registry, const RunOptions& options,
                  std::ostream& out) {
  if (options.dry_run) {
    PrintPlan(plan, registry, out);
    return kRunOk;
  }
  // Stage: config — resolve plugins of every variant first (fails fast on a misspelled name),
  // then save each variant's resolved configuration.
  std::vector<std::vector<ResolvedPlugin>> resolved;
  for (const VariantPlan& v : plan.variants) resolved.push_back(ResolvePlugins(v, registry));
  for (const VariantPlan& v : plan.variants) {
    const fs::path dir = VariantDir(plan, v);
    if (options.resume && fs::exists(dir / "DONE")) {
      TEFLOW_LOG(kInfo) << "variant " << v.name << ": finished earlier (" << (dir / "DONE").string()
                        << "), skipped";
      continue;
    }
    WriteFileAtomically((dir / "config.yaml").string(), "# resolved configuration of variant " + v.name +
                                                 " (profile " + plan.profile + ")\n" + v.tree.ToYaml());
    TEFLOW_LOG(kInfo) << "stage config: " << v.name << " -> " << (dir / "config.yaml").generic_string();
  }

  // Stage: data — open (and for synthetic sources generate) the scenes of every distinct data
  // section, both splits.
  std::vector<std::string> opened;
  for (const VariantPlan& v : plan.variants) {
    const std::string key = FindAtPath(v.tree, "data") ? FindAtPath(v.tree, "data")->ToFlow() : "";
    if (std::find(opened.begin(), opened.end(), key) != opened.end()) continue;
    opened.push_back(key);
    for (const char* split : {"train", "val"}) {
      const DataSplit data = OpenDataSplit(v.config.data(), split);
      TEFLOW_LOG(kInfo) << "stage data: " << data.description << " <- " << data.location;
    }
  }

  // Stage: labels — the label chain over the train split of every distinct (data, chain), once the
  // chain's segmenters are built; cached in label sidecars.
  bool chain_built = true;
  for (std::size_t i = 0; i < plan.variants.size(); ++i) {
    for (const ResolvedPlugin& p : resolved[i])
      if (p.yaml_path.rfind("labels.", 0) == 0 && !p.built) chain_built = false;
  }
  std::vector<std::string> labelled;
  if (chain_built) {
    for (const VariantPlan& v : plan.variants) {
      const ExperimentConfig& c = v.config;
      if (c.labels().chain().empty()) continue;
      const ConfigNode* data_node = FindAtPath(v.tree, "data");
      const ConfigNode* chain_node = FindAtPath(v.tree, "labels");
      const std::string key = (data_node ? data_node->ToFlow() : "") + "|" + (chain_node ? chain_node->ToFlow() : "");
      if (std::find(labelled.begin(), labelled.end(), key) != labelled.end()) continue;
      labelled.push_back(key);
      const DataSplit train = OpenDataSplit(c.data(), "train");
      const LabelStageReport r =
          RunLabelStage(train, c.labels().chain(), c.data().cache_dir(), static_cast<int>(c.runtime().threads()));
      TEFLOW_LOG(kInfo) << "stage labels: " << r.scenes << " train scene(s), " << r.labelled << " labelled, "
                        << r.cached << " from cache -> " << r.folder;
      for (const std::string& line : r.scene_lines) TEFLOW_LOG(kInfo) << "  " << line;
    }
  }

  // Stage: plugins — every plugin the experiment names must be built.
  std::vector<std::string> missing;
  for (std::size_t i = 0; i < plan.variants.size(); ++i) {
    for (const ResolvedPlugin& p : resolved[i]) {
      const std::string line = p.kind + "/" + p.name + ": " + p.note;
      if (!p.built && std::find(missing.begin(), missing.end(), line) == missing.end()) missing.push_back(line);
    }
  }
  if (!missing.empty()) {
    out << "\nteflow-run: stopped at stage 'plugins': " << missing.size()
        << " plugin(s) this experiment needs are not built in this tree yet:\n";
    for (const std::string& m : missing) out << "  - " << m << "\n";
    out << "Stages that ran: config (resolved configurations written under "
        << (fs::path(plan.variants.front().config.runtime().output_dir()) / plan.meta().name()).generic_string()
        << "/), data (scenes ready under " << plan.variants.front().config.data().cache_dir()
        << "/ for synthetic sources)" << (labelled.empty() ? "" : ", labels (label sidecars under the same folder)")
        << ".\nStages not available yet: " << (labelled.empty() ? "labels, " : "") << "train, eval, report.\n"
        << "Nothing was trained or evaluated; no numbers are reported.\n";
    return kRunStageUnavailable;
  }
  out << "\nteflow-run: stopped at stage 'train': the trainer is not part of this build yet.\nStages that ran: "
         "config, data, labels, plugins. Stages not available yet: train, eval, report.\n";
  return kRunStageUnavailable;
}

}  // namespace teflow
