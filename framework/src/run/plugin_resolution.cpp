// Plugin resolution of the runner: every plugin a variant names (label chain, model, supervisor and
// the supervisors added to it, metrics) found in the registry with its options validated.
#include <string>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/run/runner.hpp"
#include "variant_helpers.hpp"

namespace teflow {
namespace {

using run_detail::Where;

struct PluginSlot {
  std::vector<std::string> kinds;  // accepted kinds, first is the default
  std::string yaml_path;
  PluginRef ref;
};

std::vector<PluginSlot> Slots(const ExperimentConfig& c) {
  std::vector<PluginSlot> slots;
  for (std::size_t i = 0; i < c.labels().chain().size(); ++i)
    slots.push_back(
        {{"segmenter"}, "labels.chain[" + std::to_string(i) + "]", c.labels().chain()[i]});
  slots.push_back({{"backbone", "solver"}, "model", c.model()});
  slots.push_back({{"supervisor"},
                   "supervisor",
                   PluginRef().name(c.supervisor().name()).options(c.supervisor().options())});
  for (std::size_t i = 0; i < c.supervisor().add().size(); ++i) {
    const SupervisorTerm& t = c.supervisor().add()[i];
    slots.push_back({{"supervisor"},
                     "supervisor.add[" + std::to_string(i) + "]",
                     PluginRef().name(t.name()).options(t.options())});
  }
  for (std::size_t i = 0; i < c.eval().metrics().size(); ++i)
    slots.push_back({{"metric"}, "eval.metrics[" + std::to_string(i) + "]", c.eval().metrics()[i]});
  return slots;
}

// When the command line renamed a plugin with --set (which keeps the section's other keys, e.g.
// the old plugin's options), how to swap the whole section instead; "" otherwise.
std::string ReplaceHint(const ConfigNode& tree, const std::string& yaml_path) {
  const ConfigNode* name = FindAtPath(tree, yaml_path + ".name");
  if (!name || name->where().line != 0 || name->where().file.rfind("--set ", 0) != 0) return "";
  const ConfigNode* options = FindAtPath(tree, yaml_path + ".options");
  if (!options || options->where().file == name->where().file) return "";
  return "\n  (" + name->where().file + " renamed the plugin but kept the options of " +
         options->where().ToString() + "; to swap the whole section use --replace '" + yaml_path +
         "={name: " + name->text() + "}')";
}

}  // namespace

void RequireSized(const VariantPlan& variant) {
  if (!variant.sized) {
    throw Error("variant " + variant.name +
                ": its model has not been sized for the profile (a program calls "
                "LoadExperiment, loads the plugins, then SizeModels: teflow/run/model_sizes.hpp)");
  }
}

std::vector<ResolvedPlugin> ResolvePlugins(const VariantPlan& variant, const Registry& registry) {
  RequireSized(variant);
  std::vector<ResolvedPlugin> out;
  for (const PluginSlot& slot : Slots(variant.config)) {
    if (slot.ref.name().empty()) continue;
    ResolvedPlugin r;
    r.yaml_path = slot.yaml_path;
    r.name = slot.ref.name();
    r.where = Where(variant.tree, slot.yaml_path + ".name");
    r.options = slot.ref.options();
    for (const std::string& kind : slot.kinds) {
      if (registry.Has(kind, r.name)) {
        r.kind = kind;
        try {
          r.options = registry.Find(kind, r.name).resolve_options(slot.ref.options());
        } catch (const ConfigError& e) {
          throw ConfigError(e.what() + ReplaceHint(variant.tree, slot.yaml_path));
        }
        break;
      }
    }
    if (r.kind.empty()) {
      // Unknown everywhere: the registry's message lists what exists and suggests a name.
      registry.Find(slot.kinds.front(), r.name, r.where + ": " + slot.yaml_path + ".name");
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace teflow
