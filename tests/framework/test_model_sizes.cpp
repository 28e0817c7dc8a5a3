// The size a profile gives an experiment's model (teflow/run/model_sizes.hpp): declared by the
// plugin (Options::kProfileSizes), checked when it registers, found along the profile's extends
// chain, and always under the options an experiment, a variant or the command line states.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/model_sizes.hpp"
#include "teflow/run/runner.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

using test::ErrorOf;
using test::Fixture;

struct NetOptions {
  TEFLOW_ARG(int64_t, width) = 128;
  TEFLOW_ARG(int64_t, depth) = 2;
  TEFLOW_ARG(std::vector<double>, range) = {-5, -5, 5, 5};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, width, "channels");
    TEFLOW_FIELD(v, depth, "layers");
    TEFLOW_FIELD(v, range, "grid extent");
  }
  void Validate(OptionsCheck& c) const { TEFLOW_REQUIRE(c, width_ >= 1, width, ">= 1"); }
};

struct SizedNetOptions : NetOptions {
  static constexpr const char* kProfileSizes = R"(
smoke: {range: [-1, -1, 1, 1], width: 4}
cpu: {width: 16}
)";
};

template <class O>
class Net final : public Backbone {
 public:
  using Options = O;
  explicit Net(const Options&) {}
  BackboneNeeds Needs() const override { return BackboneNeeds::ForFrames(2); }
  std::vector<torch::Tensor> Forward(const Batch&) override { return {}; }
};

struct MisspelledSizes : NetOptions {
  static constexpr const char* kProfileSizes = "cpu: {widht: 16}";
};
struct RefusedSizes : NetOptions {
  static constexpr const char* kProfileSizes = "smoke: {width: 0}";
};
struct NotAMapSizes : NetOptions {
  static constexpr const char* kProfileSizes = "cpu: 16";
};

Registry& TestRegistry() {
  static Registry* registry = [] {
    auto* r = new Registry();
    r->Register<Backbone, Net<SizedNetOptions>>("sized_net", "declares smoke and cpu sizes");
    r->Register<Backbone, Net<NetOptions>>("plain_net", "declares no sizes");
    return r;
  }();
  return *registry;
}

ExperimentPlan Sized(const std::string& profile) {
  ExperimentRequest request;
  request.profile = profile;
  ExperimentPlan plan = LoadExperiment(Fixture("exp_sizes.yaml"), request);
  SizeModels(plan, TestRegistry());
  return plan;
}

const VariantPlan& Variant(const ExperimentPlan& plan, const std::string& name) {
  for (const VariantPlan& v : plan.variants)
    if (v.name == name) return v;
  throw std::runtime_error("no variant " + name);
}

TEST(ModelSizes, RegistrationParsesTheDeclaredSizes) {
  const PluginEntry& sized = TestRegistry().Find("backbone", "sized_net");
  EXPECT_EQ(sized.profile_sizes.Keys(), (std::vector<std::string>{"smoke", "cpu"}));
  EXPECT_EQ(sized.profile_sizes.At("cpu").At("width").AsInt(), 16);
  EXPECT_EQ(TestRegistry().Find("backbone", "plain_net").profile_sizes.size(), 0u);
}

TEST(ModelSizes, SizesTheModelUnderTheOptionsTheExperimentStates) {
  const ExperimentPlan smoke = Sized("smoke");
  const VariantPlan& plain = Variant(smoke, "plain");
  EXPECT_TRUE(plain.sized);
  EXPECT_EQ(plain.model_size, "smoke");
  // The size's keys and the file's, in the order the options declare them.
  EXPECT_EQ(plain.tree.At("model").At("options").ToFlow(),
            "{width: 4, depth: 3, range: [-1, -1, 1, 1]}");
  EXPECT_EQ(plain.config.model().options().At("width").AsInt(), 4);  // config rebuilt
  EXPECT_NE(plain.tree.At("model").At("options").At("width").where().ToString().find(
                "sized_net Options::kProfileSizes"),
            std::string::npos);
  // A variant's per-profile entry and a --set are stated options: they win over the size.
  EXPECT_EQ(Variant(smoke, "smoke_wide").config.model().options().At("width").AsInt(), 2);
  EXPECT_EQ(Variant(smoke, "wide").config.model().options().At("width").AsInt(), 64);
  ExperimentRequest request;
  request.profile = "smoke";
  request.overrides = {ParseOverride("model.options.width=7")};
  request.only = {"plain"};
  ExperimentPlan overridden = LoadExperiment(Fixture("exp_sizes.yaml"), request);
  SizeModels(overridden, TestRegistry());
  EXPECT_EQ(overridden.variants[0].config.model().options().At("width").AsInt(), 7);
  EXPECT_EQ(overridden.variants[0].config.model().options().At("range").size(), 4u);
}

TEST(ModelSizes, AProfileWithoutASizeTakesTheOneItExtendsElseTheDefaults) {
  const ExperimentPlan laptop = Sized("laptop");
  EXPECT_EQ(laptop.profile_chain, (std::vector<std::string>{"laptop", "cpu"}));
  EXPECT_EQ(Variant(laptop, "plain").model_size, "cpu");
  EXPECT_EQ(Variant(laptop, "plain").tree.At("model").At("options").ToFlow(),
            "{width: 16, depth: 3}");
  const ExperimentPlan huge = Sized("huge");
  EXPECT_EQ(Variant(huge, "plain").model_size, "");
  EXPECT_EQ(Variant(huge, "plain").tree.At("model").At("options").ToFlow(), "{depth: 3}");
  // A plugin that declares no sizes, and a name the registry does not know, are left as written.
  const ExperimentPlan cpu = Sized("cpu");
  EXPECT_EQ(Variant(cpu, "plain_net").model_size, "");
  EXPECT_EQ(Variant(cpu, "plain_net").tree.At("model").Find("options"), nullptr);
  EXPECT_EQ(Variant(cpu, "unknown").tree.At("model").At("options").ToFlow(), "{depth: 1}");
  EXPECT_TRUE(Variant(cpu, "unknown").sized);
}

TEST(ModelSizes, StagesRefuseAVariantThatWasNotSized) {
  ExperimentRequest request;
  request.profile = "cpu";
  const ExperimentPlan plan = LoadExperiment(Fixture("exp_sizes.yaml"), request);
  EXPECT_FALSE(plan.variants[0].sized);
  EXPECT_NE(ErrorOf<Error>([&] {
              ResolvePlugins(plan.variants[0], TestRegistry());
            }).find("has not been sized for the profile"),
            std::string::npos);
}

TEST(ModelSizes, SizesTheOptionsRefuseFailTheRegistrationNamingThePlugin) {
  Registry registry;
  const std::string misspelled = ErrorOf<PluginLoadError>(
      [&] { registry.Register<Backbone, Net<MisspelledSizes>>("misspelled_net", "bad sizes"); });
  EXPECT_NE(misspelled.find("backbone/misspelled_net"), std::string::npos) << misspelled;
  EXPECT_NE(misspelled.find("unknown key 'widht' (did you mean 'width'?)"), std::string::npos)
      << misspelled;
  const std::string refused = ErrorOf<PluginLoadError>(
      [&] { registry.Register<Backbone, Net<RefusedSizes>>("refused_net", "bad sizes"); });
  EXPECT_NE(refused.find("width = 0"), std::string::npos) << refused;
  const std::string not_a_map = ErrorOf<PluginLoadError>(
      [&] { registry.Register<Backbone, Net<NotAMapSizes>>("scalar_net", "bad sizes"); });
  EXPECT_NE(not_a_map.find("cpu: an options map"), std::string::npos) << not_a_map;
  EXPECT_FALSE(registry.Has("backbone", "misspelled_net"));
}

}  // namespace
}  // namespace teflow
