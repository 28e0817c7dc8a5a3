// override_flags.hpp — the command-line flags that change an experiment, shared by teflow-run and
// the teflow subcommands that load one:
//   --replace PATH=YAML        the node at PATH replaced whole, e.g. another supervisor without
//                              the inherited options: --replace 'supervisor={name: smoothness}'
//   --add-supervisor YAML      one more supervisor in the objective (supervisor.add), e.g.
//                              --add-supervisor '{name: smoothness, weight: 0.1, options: {k: 8}}'
//   --set PATH=YAML            a value set, maps deep-merged: --set train.lr=1e-3
// Applied after everything in the file, in this order (so --set can adjust what --replace put).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"

namespace teflow_apps {

struct OverrideFlags {
  std::vector<std::string> sets, replaces, adds;

  void AddTo(CLI::App* app) {
    app->add_option(
        "--set", sets, "override a value: --set train.lr=1e-3 (repeatable; maps are merged)");
    app->add_option("--replace",
                    replaces,
                    "replace a whole section: --replace 'supervisor={name: smoothness, options: "
                    "{k: 4}}' (repeatable)");
    app->add_option("--add-supervisor",
                    adds,
                    "add a supervisor's weighted terms to the objective: --add-supervisor "
                    "'{name: smoothness, weight: 0.1}' (repeatable)");
  }

  std::vector<teflow::Override> Parse() const {
    std::vector<teflow::Override> out;
    for (const std::string& r : replaces)
      out.push_back(teflow::ParseOverride(r, "--replace", teflow::Override::Mode::kReplace));
    for (const std::string& a : adds) out.push_back(teflow::ParseAddSupervisor(a));
    for (const std::string& s : sets) out.push_back(teflow::ParseOverride(s));
    return out;
  }

  /// For the subcommands whose --experiment is optional: throws ConfigError when --variant,
  /// --profile or an override is given without it.
  void RefuseWithoutExperiment(const std::string& variant, const std::string& profile) const {
    if (!variant.empty() || !profile.empty() || !sets.empty() || !replaces.empty() ||
        !adds.empty()) {
      throw teflow::ConfigError(
          "--variant, --profile, --set, --replace and --add-supervisor need --experiment");
    }
  }
};

}  // namespace teflow_apps
