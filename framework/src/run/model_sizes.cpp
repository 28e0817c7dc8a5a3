#include "teflow/run/model_sizes.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace teflow {

const PluginEntry* FindModelEntry(const Registry& registry, const std::string& name) {
  for (const char* kind : {"backbone", "solver"})
    if (registry.Has(kind, name)) return &registry.Find(kind, name);
  return nullptr;
}

namespace {

// `options` with its keys in the order the plugin's Options declare them; keys it does not
// declare (ResolvePlugins refuses them later, naming the accepted ones) stay last, in order.
ConfigNode InDeclaredOrder(const ConfigNode& options, const std::vector<OptionDoc>& docs) {
  ConfigNode out = ConfigNode::Map(options.where());
  std::vector<std::string> placed;
  for (const OptionDoc& d : docs) {
    const std::string key = d.key.substr(0, d.key.find('.'));
    if (std::find(placed.begin(), placed.end(), key) != placed.end()) continue;
    if (const ConfigNode* value = options.Find(key)) {
      out.Set(key, *value);
      placed.push_back(key);
    }
  }
  for (const auto& [key, value] : options.entries())
    if (std::find(placed.begin(), placed.end(), key) == placed.end()) out.Set(key, value);
  return out;
}

}  // namespace

void SizeModels(ExperimentPlan& plan, const Registry& registry) {
  for (VariantPlan& v : plan.variants) {
    v.sized = true;
    v.model_size.clear();
    ConfigNode* model = v.tree.Find("model");
    const ConfigNode* name = model && model->IsMap() ? model->Find("name") : nullptr;
    if (!name || !name->IsScalar()) continue;
    const PluginEntry* entry = FindModelEntry(registry, name->text());
    if (!entry) continue;
    const ConfigNode* size = nullptr;
    for (const std::string& profile : plan.profile_chain) {
      if ((size = entry->profile_sizes.Find(profile))) {
        v.model_size = profile;
        break;
      }
    }
    if (!size) continue;
    const ConfigNode* given = model->Find("options");
    const ConfigNode options =
        given && !given->IsNull() ? DeepMerge(*size, *given) : ConfigNode(*size);
    model->Set("options", InDeclaredOrder(options, entry->describe_options()));
    v.tree.SetPaths();
    v.config = OptionsFromConfig<ExperimentConfig>(v.tree);
  }
}

}  // namespace teflow
