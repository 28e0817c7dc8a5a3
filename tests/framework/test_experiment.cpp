// Experiment resolution: profiles, variants, --set, --only, and their errors.
#include <gtest/gtest.h>

#include <tuple>

#include "teflow/core/error.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/session.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

using test::ErrorOf;
using test::Fixture;

// A shipped experiment resolved and its models sized by the built plugins, as teflow-run does.
ExperimentPlan LoadShipped(const std::string& name, const ExperimentRequest& request = {}) {
  static const bool loaded = [] {
    const PluginLoadReport report = LoadSessionPlugins({});
    EXPECT_TRUE(report.failures.empty()) << DescribeLoadFailures(report);
    return true;
  }();
  (void)loaded;
  ExperimentPlan plan =
      LoadExperiment(std::string(TEFLOW_SOURCE_DIR) + "/experiments/" + name + ".yaml", request);
  SizeModels(plan, Registry::Global());
  return plan;
}

TEST(Experiment, VariantsResolveInFileOrderOverTheProfile) {
  ExperimentRequest request;
  request.profile = "quick";
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_basic.yaml"), request);
  EXPECT_EQ(plan.profile, "quick");
  EXPECT_EQ(plan.profiles, (std::vector<std::string>{"quick", "slow"}));
  ASSERT_EQ(plan.variants.size(), 2u);
  EXPECT_EQ(plan.meta().name(), "exp_basic");  // defaults to the file stem
  const VariantPlan& small = plan.variants[0];
  EXPECT_EQ(small.name, "small");
  EXPECT_EQ(small.description, "small weight");
  EXPECT_EQ(small.config.train().epochs(), 1);  // profile
  EXPECT_EQ(small.config.supervisor().options().At("weight").AsDouble(), 0.1);
  EXPECT_EQ(small.paper.At("m.value").AsDouble(), 0.5);
  const VariantPlan& big = plan.variants[1];
  EXPECT_EQ(big.config.train().epochs(), 2);  // variant wins over profile
  EXPECT_DOUBLE_EQ(big.config.train().lr(), 0.01);
}

TEST(Experiment, ProfileMapsDeepMergeAndSetWinsLast) {
  ExperimentRequest request;
  request.profile = "slow";
  request.overrides = {ParseOverride("train.epochs=9"), ParseOverride("train.lr=3e-4")};
  request.only = {"small"};
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_basic.yaml"), request);
  ASSERT_EQ(plan.variants.size(), 1u);
  EXPECT_EQ(plan.variants[0].config.train().epochs(), 9);
  EXPECT_EQ(plan.variants[0].config.train().batch_size(), 8);
  EXPECT_DOUBLE_EQ(plan.variants[0].config.train().lr(), 3e-4);
  EXPECT_EQ(plan.variants[0].tree.At("train").At("lr").where().ToString(), "--set train.lr=3e-4");
}

TEST(Experiment, UnknownProfileAndVariantListTheAcceptedNames) {
  ExperimentRequest request;
  request.profile = "quik";
  EXPECT_NE(ErrorOf([&] { LoadExperiment(Fixture("exp_basic.yaml"), request); })
                .find("profile 'quik' is not defined (did you mean 'quick'?); profiles in this "
                      "experiment: quick, slow"),
            std::string::npos);
  ExperimentRequest only;
  only.profile = "quick";
  only.only = {"smal"};
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Fixture("exp_basic.yaml"), only);
            }).find("no variant 'smal' (did you mean 'small'?); variants: small, big"),
            std::string::npos);
}

TEST(Experiment, ErrorsPointAtTheLineThatWroteTheValue) {
  const std::string set = ErrorOf([] { LoadExperiment(Fixture("exp_bad_set.yaml")); });
  EXPECT_NE(
      set.find(
          "exp_bad_set.yaml:4:25: train.epochz: unknown key 'epochz' (did you mean 'epochs'?)"),
      std::string::npos)
      << set;
  const std::string value = ErrorOf([] { LoadExperiment(Fixture("exp_bad_value.yaml")); });
  EXPECT_NE(value.find("train: invalid configuration."), std::string::npos) << value;
  EXPECT_NE(value.find("lr = -0.5. Violated constraint: lr > 0"), std::string::npos) << value;
  const std::string section = ErrorOf([] { LoadExperiment(Fixture("exp_unknown_section.yaml")); });
  EXPECT_NE(section.find(
                "exp_unknown_section.yaml:2:3: trian: unknown key 'trian' (did you mean 'train'?)"),
            std::string::npos)
      << section;
  const std::string paper = ErrorOf([] { LoadExperiment(Fixture("exp_bad_paper.yaml")); });
  EXPECT_NE(paper.find("unknown key 'm.valeu' (did you mean 'm.value'?)"), std::string::npos)
      << paper;
  ExperimentRequest bad_set;
  bad_set.overrides = {ParseOverride("train.epochs=many")};
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Fixture("exp_bad_value.yaml"), bad_set);
            }).find("--set train.epochs=many: train.epochs = 'many': expected an integer"),
            std::string::npos);
}

TEST(Experiment, VariantReplaceSwapsWholeNodesAndProfilesApplyPerVariant) {
  ExperimentRequest request;
  request.profile = "quick";
  request.only = {"base", "other"};
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_replace.yaml"), request);
  ASSERT_EQ(plan.variants.size(), 2u);
  EXPECT_EQ(plan.variants[0].config.supervisor().options().Keys(),
            (std::vector<std::string>{"candidate_pool", "top_k"}));
  EXPECT_EQ(plan.variants[0].config.train().epochs(), 1);
  const ConfigNode& other = plan.variants[1].config.supervisor().options();
  EXPECT_EQ(plan.variants[1].config.supervisor().name(), "seflow");
  // replaced, not merged: the teflow keys are gone; set merges into the new node; the variant's
  // quick entry wins over the profile and over set.
  EXPECT_EQ(other.Keys(), (std::vector<std::string>{"truncate", "min_dynamic_points"}));
  EXPECT_DOUBLE_EQ(other.At("truncate").AsDouble(), 1.0);
  EXPECT_EQ(plan.variants[1].config.train().epochs(), 2);
  request.profile = "slow";
  const ExperimentPlan slow = LoadExperiment(Fixture("exp_replace.yaml"), request);
  EXPECT_EQ(slow.variants[1].config.train().epochs(), 50);  // no slow entry: the profile's value
  EXPECT_DOUBLE_EQ(slow.variants[1].config.supervisor().options().At("truncate").AsDouble(), 2.0);
  // A variant's profile that the experiment does not define is an error naming it.
  ExperimentRequest typo;
  typo.profile = "quick";
  EXPECT_NE(ErrorOf([&] { LoadExperiment(Fixture("exp_replace.yaml"), typo); })
                .find("variants.typo.profiles.quik: not a profile of this experiment (did you mean "
                      "'quick'?)"),
            std::string::npos);
}

TEST(Experiment, CommandLineReplaceSwapsASectionAndAddSupervisorAppendsToTheObjective) {
  ExperimentRequest request;
  request.profile = "quick";
  request.only = {"base"};
  // --set of a new name keeps the inherited options; --replace drops them; --set after it adjusts.
  request.overrides = {
      ParseOverride(
          "supervisor={name: smoothness, options: {k: 4}}", "--replace", Override::Mode::kReplace),
      ParseAddSupervisor("{name: seflow, weight: 0.5}"),
      ParseAddSupervisor("{name: deflow}"),
      ParseOverride("supervisor.options.radius=2")};
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_replace.yaml"), request);
  const SupervisorSection& s = plan.variants[0].config.supervisor();
  EXPECT_EQ(s.name(), "smoothness");
  EXPECT_EQ(s.options().Keys(), (std::vector<std::string>{"k", "radius"}));
  ASSERT_EQ(s.add().size(), 2u);
  EXPECT_EQ(s.add()[0].name(), "seflow");
  EXPECT_DOUBLE_EQ(s.add()[0].weight(), 0.5);
  EXPECT_EQ(s.add()[1].name(), "deflow");
  EXPECT_DOUBLE_EQ(s.add()[1].weight(), 1.0);
  EXPECT_EQ(
      plan.variants[0].tree.At("supervisor").At("add").items()[0].At("name").where().ToString(),
      "--add-supervisor {name: seflow, weight: 0.5}");
  EXPECT_NE(ErrorOf([] {
              ParseAddSupervisor("[a, b]");
            }).find("--add-supervisor [a, b]: expected a map with at least a name"),
            std::string::npos);
  ExperimentRequest negative;
  negative.profile = "quick";
  negative.overrides = {ParseAddSupervisor("{name: seflow, weight: -2}")};
  const std::string e = ErrorOf([&] { LoadExperiment(Fixture("exp_replace.yaml"), negative); });
  EXPECT_NE(e.find("--add-supervisor {name: seflow, weight: -2}: supervisor.add[0].weight = -2. "
                   "Violated constraint: "
                   "weight >= 0 and finite"),
            std::string::npos)
      << e;
}

TEST(Experiment, PaperNumbersAreWithheldWhenTheCommandLineChangesTheMethod) {
  ExperimentRequest request;
  request.profile = "quick";
  request.only = {"small"};
  EXPECT_EQ(LoadExperiment(Fixture("exp_basic.yaml"), request).variants[0].paper_withheld, "");
  request.overrides = {ParseOverride("train.lr=1e-3")};  // the recipe, not the method
  EXPECT_EQ(LoadExperiment(Fixture("exp_basic.yaml"), request).variants[0].paper_withheld, "");
  request.overrides = {ParseAddSupervisor("{name: smoothness, weight: 0.1}")};
  EXPECT_EQ(LoadExperiment(Fixture("exp_basic.yaml"), request).variants[0].paper_withheld,
            "the command line changed its supervisor, so the paper's numbers belong to another "
            "configuration");
  request.overrides = {ParseOverride("model.name=flow4d"),
                       ParseOverride("data.source=h5:somewhere")};
  EXPECT_EQ(LoadExperiment(Fixture("exp_basic.yaml"), request).variants[0].paper_withheld,
            "the command line changed its model and data kind, so the paper's numbers belong to "
            "another configuration");
}

TEST(Experiment, AFileThatExtendsAnotherDropsAnInheritedVariantByNullingIt) {
  ExperimentRequest request;
  request.profile = "quick";
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_drop_variant.yaml"), request);
  ASSERT_EQ(plan.variants.size(), 1u);
  EXPECT_EQ(plan.variants[0].name, "small");
  request.only = {"big"};
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Fixture("exp_drop_variant.yaml"), request);
            }).find("has no variant 'big'"),
            std::string::npos);
}

TEST(Experiment, AVariantsExtendsMergesFragmentsIntoThatVariantOnly) {
  ExperimentRequest request;
  request.profile = "quick";
  request.only = {"paper", "released"};
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_variant_extends.yaml"), request);
  ASSERT_EQ(plan.variants.size(), 2u);
  EXPECT_FALSE(plan.variants[0].config.supervisor().options().Find("weight_formula"));
  EXPECT_EQ(plan.variants[0].config.targets().max_windows(), 7);  // the targets section is accepted
  const ExperimentConfig& released = plan.variants[1].config;
  EXPECT_EQ(released.supervisor().options().At("weight_formula").AsString(), "reference");
  EXPECT_EQ(released.supervisor().options().At("candidate_pool").AsString(),
            "both");                                                  // merged, not replaced
  EXPECT_EQ(released.supervisor().options().At("top_k").AsInt(), 3);  // set wins over extends
  EXPECT_EQ(released.train().epochs(), 4);  // the fragment wins over the profile (applied after it)
  ExperimentRequest missing;
  missing.profile = "quick";
  missing.only = {"missing"};
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Fixture("exp_variant_extends.yaml"), missing);
            }).find("variants.missing.extends: "),
            std::string::npos);
}

TEST(Experiment, ProfileExtendsAnotherProfileWhoseOverridesApplyFirst) {
  const auto train = [](const char* profile) {
    ExperimentRequest request;
    request.profile = profile;
    return LoadExperiment(Fixture("exp_profile_extends.yaml"), request)
        .variants.at(0)
        .config.train();
  };
  EXPECT_EQ(train("base").epochs(), 3);
  EXPECT_EQ(train("child").epochs(), 7);         // its own key wins over the base's
  EXPECT_DOUBLE_EQ(train("child").lr(), 0.001);  // the base's key
  EXPECT_EQ(train("grandchild").epochs(), 7);
  EXPECT_DOUBLE_EQ(train("grandchild").lr(), 0.001);
  EXPECT_EQ(train("grandchild").batch_size(), 4);
}

TEST(Experiment, ProfileExtendsNamesAnExistingProfileWithoutACircle) {
  const auto error = [](const char* profile) {
    ExperimentRequest request;
    request.profile = profile;
    return ErrorOf([&] { LoadExperiment(Fixture("exp_profile_extends.yaml"), request); });
  };
  EXPECT_NE(error("typo").find("profiles.typo.extends = 'bsae': not a profile of this experiment "
                               "(did you mean 'base'?)"),
            std::string::npos)
      << error("typo");
  EXPECT_NE(error("listed").find("profiles.listed.extends: the name of another profile"),
            std::string::npos)
      << error("listed");
  EXPECT_NE(error("loop_a").find("the profiles extend each other in a circle (loop_a, loop_b, "
                                 "loop_a)"),
            std::string::npos)
      << error("loop_a");
}

// compare_baselines' own profile is the cpu profile (data, model, training but its length)
// scoring 8 frames.
TEST(Experiment, BaselinesProfileIsTheCpuProfileScoringEightFrames) {
  ExperimentRequest cpu;
  cpu.profile = "cpu";
  const ExperimentPlan on_cpu = LoadShipped("compare_baselines", cpu);
  const ExperimentPlan on_baselines = LoadShipped("compare_baselines");  // its default profile
  EXPECT_EQ(on_baselines.profile, "baselines");
  ASSERT_EQ(on_cpu.variants.size(), on_baselines.variants.size());
  for (std::size_t i = 0; i < on_cpu.variants.size(); ++i) {
    for (const char* section : {"data", "model", "supervisor", "labels"}) {
      EXPECT_EQ(on_baselines.variants[i].tree.At(section).ToFlow(),
                on_cpu.variants[i].tree.At(section).ToFlow())
          << on_cpu.variants[i].name << " " << section;
    }
    // Training as the cpu profile's, 4 epochs instead of 6 (the lr halves for the last one).
    const ConfigNode& train = on_baselines.variants[i].tree.At("train");
    for (const std::string& key : train.Keys()) {
      if (key == "epochs" || key == "scheduler") continue;
      EXPECT_EQ(train.At(key).ToFlow(), on_cpu.variants[i].tree.At("train").At(key).ToFlow())
          << on_cpu.variants[i].name << " train." << key;
    }
    EXPECT_EQ(on_baselines.variants[i].config.train().epochs(), 4);
    EXPECT_EQ(on_cpu.variants[i].config.train().epochs(), 6);
    EXPECT_EQ(train.At("scheduler").At("step_size").AsInt(), 3);
    EXPECT_EQ(on_baselines.variants[i].model_size, on_cpu.variants[i].model_size);
    EXPECT_EQ(on_baselines.variants[i].config.eval().max_frames(), 8);
    EXPECT_EQ(on_baselines.variants[i].config.eval().first_frame(), 3);
  }
}

TEST(Experiment, ShippedAblatePoolResolvesForEveryProfile) {
  const std::string file = std::string(TEFLOW_SOURCE_DIR) + "/experiments/ablate_pool.yaml";
  for (const char* profile : {"smoke", "cpu", "paper"}) {
    ExperimentRequest request;
    request.profile = profile;
    const ExperimentPlan plan = LoadExperiment(file, request);
    ASSERT_EQ(plan.variants.size(), 3u) << profile;
    EXPECT_EQ(plan.variants[0].name, "internal_only");
    EXPECT_EQ(plan.variants[0].config.supervisor().options().At("candidate_pool").AsString(),
              "internal");
    EXPECT_EQ(plan.variants[2].config.supervisor().options().At("candidate_pool").AsString(),
              "both");
    EXPECT_EQ(plan.variants[2].paper.At("bucketed_epe.dynamic.mean").AsDouble(), 0.265);
    EXPECT_EQ(plan.meta().paper_table(), "tab:candidate_pool");
  }
  ExperimentRequest paper;
  paper.profile = "paper";
  EXPECT_EQ(LoadExperiment(file, paper).variants[0].config.train().batch_size(), 20);
  EXPECT_EQ(LoadExperiment(file).profile, "cpu");  // default_profile
}

TEST(Experiment, EveryShippedExperimentResolvesForEveryProfile) {
  // file -> (variants, reference variant, its paper Mean)
  const std::vector<std::tuple<std::string, std::size_t, std::string, double>> shipped = {
      {"ablate_pool", 3, "both", 0.265},
      {"ablate_voting", 4, "teflow", 0.265},
      {"ablate_params", 7, "default", 0.265},
      {"ablate_frames", 6, "teflow_5", 0.265},
      {"ablate_loss", 5, "all", 0.265},
      {"ablate_dcls", 3, "both", 0.265},
      {"ablate_backbone", 2, "deltaflow", 0.265},
      {"compare_baselines", 11, "teflow", 0.205},
      {"compare_baselines_deltaflow", 4, "teflow", 0.205}};
  for (const auto& [name, count, reference, mean] : shipped) {
    for (const char* profile : {"smoke", "cpu", "paper"}) {
      ExperimentRequest request;
      request.profile = profile;
      const ExperimentPlan plan = LoadShipped(name, request);
      ASSERT_EQ(plan.variants.size(), count) << name;
      EXPECT_EQ(plan.meta().reference_variant(), reference) << name;
      for (const VariantPlan& v : plan.variants) {
        if (v.name == reference) {
          EXPECT_DOUBLE_EQ(v.paper.At("bucketed_epe.dynamic.mean").AsDouble(), mean) << name;
        }
        // Every row has the paper's numbers but compare_baselines' paper-literal TeFlow, which
        // the paper does not report apart (its TeFlow numbers are on the main job's recipe).
        EXPECT_EQ(v.paper.Keys().empty(), v.name == "teflow_paper_equations")
            << name << "/" << v.name;
        // Every shipped model declares its size for the three profiles (ego_motion has none).
        if (v.config.model().name() != "ego_motion") {
          EXPECT_EQ(v.model_size, profile) << name << "/" << v.name;
        }
      }
    }
  }
  // The switches land where the paper's rows need them.
  ExperimentRequest smoke;
  smoke.profile = "smoke";
  const auto variant = [&](const std::string& file, const std::string& name) {
    for (VariantPlan& v : LoadShipped(file, smoke).variants)
      if (v.name == name) return v;
    ADD_FAILURE() << file << " has no variant " << name;
    return VariantPlan();
  };
  const VariantPlan seflow = variant("ablate_frames", "seflow_2");
  EXPECT_EQ(seflow.config.supervisor().name(), "seflow");
  EXPECT_EQ(seflow.config.supervisor().options().Keys(), std::vector<std::string>{});
  EXPECT_EQ(seflow.config.model().options().At("num_frames").AsInt(), 2);
  const VariantPlan flow4d = variant("ablate_backbone", "flow4d");
  EXPECT_EQ(flow4d.config.model().name(), "flow4d");
  EXPECT_EQ(flow4d.config.model().options().At("model_size").AsInt(), 4);  // its smoke size
  EXPECT_EQ(flow4d.config.model().options().Find("planes"), nullptr);      // no DeltaFlow key
  const VariantPlan deltaflow = variant("ablate_backbone", "deltaflow");
  EXPECT_EQ(deltaflow.config.model().options().At("planes").ToFlow(),
            "[4, 8, 8, 8, 8, 8, 8, 8, 8, 4]");  // backbone/deltaflow's smoke size
  EXPECT_EQ(variant("ablate_voting", "no_consensus")
                .config.supervisor()
                .options()
                .At("consensus")
                .AsBool(),
            false);
  EXPECT_EQ(variant("ablate_params", "k_20").config.supervisor().options().At("top_k").AsInt(), 20);
  EXPECT_EQ(variant("ablate_loss", "dcls")
                .config.supervisor()
                .options()
                .At("weights")
                .At("chamfer")
                .AsDouble(),
            0.0);
  EXPECT_EQ(
      variant("ablate_dcls", "point").config.supervisor().options().At("dcls_terms").AsString(),
      "point");
  EXPECT_EQ(variant("compare_baselines", "seflowpp").config.supervisor().name(), "seflowpp");
  EXPECT_EQ(variant("compare_baselines", "voteflow").config.model().name(), "voteflow");
  EXPECT_EQ(variant("compare_baselines", "voteflow").config.supervisor().name(), "seflow");
  // A solver row replaces the whole model section: no DeltaFlow key reaches the solver, which
  // gets its own smoke size.
  const VariantPlan nsfp = variant("compare_baselines", "nsfp");
  EXPECT_EQ(nsfp.config.model().name(), "nsfp");
  EXPECT_EQ(nsfp.config.model().options().At("iterations").AsInt(), 20);  // its smoke size
  EXPECT_EQ(nsfp.config.model().options().Find("planes"), nullptr);
  ExperimentRequest baselines;
  baselines.profile = "baselines";
  const ExperimentPlan compare = LoadShipped("compare_baselines", baselines);
  for (const VariantPlan& v : compare.variants) {
    EXPECT_EQ(v.config.eval().max_frames(), 8) << v.name;
    EXPECT_EQ(v.config.eval().first_frame(), 3) << v.name;
  }
}

}  // namespace
}  // namespace teflow
