// The runner's plan, as `teflow-run --dry-run` and the start of every run print it: per variant its
// output folder, data, training, evaluation, runtime, the paper's numbers and every plugin with its
// resolved options.
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "teflow/core/suggest.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/runner.hpp"
#include "variant_helpers.hpp"

namespace teflow {

using run_detail::IsSolverVariant;
using run_detail::Number;
using run_detail::VariantDir;

namespace {

std::string Indent(const std::string& text, int spaces) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line))
    out += std::string(static_cast<std::size_t>(spaces), ' ') + line + "\n";
  return out;
}

// Which size the model got for the profile, and where it is declared.
std::string ModelSizeLine(const ExperimentPlan& plan,
                          const VariantPlan& v,
                          const Registry& registry) {
  const PluginEntry* entry = FindModelEntry(registry, v.config.model().name());
  if (!entry) return "-";
  const std::string key = entry->info.Key();
  const std::vector<std::string> declared = entry->profile_sizes.Keys();
  if (!v.model_size.empty()) {
    return "the " + v.model_size + " size declared by " + key +
           " (model options the experiment or the command line states win)";
  }
  if (declared.empty()) return "the defaults of " + key + " (it declares no sizes)";
  return "the defaults of " + key + " (it declares sizes for " + JoinNames(declared) +
         ", not for " + JoinNames(plan.profile_chain) + ")";
}

}  // namespace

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
    if (!v.paper_withheld.empty()) out << "  paper numbers not shown: " << v.paper_withheld << "\n";
    out << "  output      " << VariantDir(plan, v).generic_string() << "/\n";
    const DataSection& d = c.data();
    out << "  data        "
        << (d.train().empty() && d.val().empty()
                ? d.source()
                : "train " + (d.train().empty() ? d.source() : d.train()) + ", val " +
                      (d.val().empty() ? d.source() : d.val()))
        << " (" << d.train_scenes() << " train + " << d.val_scenes() << " val scenes x "
        << d.frames_per_scene() << " frames, seed " << d.seed() << ", cache " << d.cache_dir()
        << "/)\n";
    const TrainSection& t = c.train();
    if (IsSolverVariant(c, registry)) {
      out << "  train       none: solver/" << c.model().name()
          << " is fitted per evaluated pair (seed " << t.seed() << " + k for the k-th)";
    } else {
      out << "  train       " << t.epochs() << " epochs, batch " << t.batch_size() << ", "
          << t.optimizer() << " lr " << Number(t.lr());
      if (t.scheduler().name() == "step")
        out << ", step lr x" << Number(t.scheduler().gamma()) << " every "
            << t.scheduler().step_size() << " epochs";
      out << ", grad clip " << Number(t.grad_clip()) << ", seed " << t.seed();
      if (t.max_steps() > 0) out << ", at most " << t.max_steps() << " steps";
      if (t.sync_batch_norm()) out << ", batch norm synchronised over the ranks";
    }
    out << "\n  eval        split " << c.eval().split()
        << (c.eval().max_frames() > 0
                ? ", " + std::to_string(c.eval().max_frames()) + " frames spread evenly"
                : "")
        << (c.eval().first_frame() > 0 ? ", from t = " + std::to_string(c.eval().first_frame())
                                       : "")
        << "\n";
    out << "  model size  " << ModelSizeLine(plan, v, registry) << "\n";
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
      out << "    " << std::left << std::setw(28) << (p.kind + "/" + p.name) << std::setw(20)
          << p.yaml_path;
      out << "built"
          << (registry.Find(p.kind, p.name).info.oracle ? " (oracle: reads the ground truth)" : "")
          << "\n      options (resolved):\n"
          << Indent(p.options.ToYaml(), 8);
    }
  }
}

}  // namespace teflow
