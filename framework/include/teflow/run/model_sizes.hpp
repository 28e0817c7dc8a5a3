// teflow/run/model_sizes.hpp — the size a profile gives an experiment's model.
//
// A profile (experiments/base/profiles.yaml) names the data, the training budget and the
// evaluation; the model's plugin declares its own size per profile beside its defaults
// (`static constexpr const char* kProfileSizes` in its Options: YAML mapping a profile name to
// options, e.g. widths, grid and range; docs/writing-a-plugin.md, "Sizes per profile").
//
// SizeModels gives each variant's model (a backbone or a solver in `model:`) the size of the first
// profile of the active profile's chain — the profile itself, then the one it `extends`, and so on
// — that the plugin declares. The size lies *under* what the files and the command line wrote: an
// option an experiment, a variant or --set states always wins, so an experiment can still override
// one width. A plugin that declares none of the chain's profiles keeps its defaults (the
// references'); the plan says which size each variant got. The model's options come out in the
// order its Options declare them.
#pragma once

#include <string>

#include "teflow/core/export.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

/// The registry entry of the model plugin `name`: a backbone, else a solver (the kinds `model:`
/// accepts); nullptr when neither is registered.
TEFLOW_API const PluginEntry* FindModelEntry(const Registry& registry, const std::string& name);

/// Size every variant's model from `registry` (its plugins loaded) for `plan.profile_chain`;
/// rebuilds `config` from the sized `tree` and sets `sized` and `model_size`. A model name the
/// registry does not know is left as it is (ResolvePlugins then names what exists).
TEFLOW_API void SizeModels(ExperimentPlan& plan, const Registry& registry);

}  // namespace teflow
