// Options structs: defaults, strict types, unknown keys, choices, constraints, nesting, docs.
#include <gtest/gtest.h>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

struct InnerOptions {
  TEFLOW_ARG(std::int64_t, k) = 5;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, k, "candidates per frame");
  }
  void Validate(OptionsCheck& c) const { TEFLOW_REQUIRE(c, k_ > 0, k, "k > 0"); }
};

struct DemoOptions {
  TEFLOW_ARG(double, weight) = 1.0;
  TEFLOW_ARG(int, iterations) = 4;
  TEFLOW_ARG(bool, enabled) = true;
  TEFLOW_ARG(std::string, mode) = "both";
  TEFLOW_ARG(std::vector<double>, voxel_size) = std::vector<double>{0.15, 0.15, 0.15};
  TEFLOW_ARG(InnerOptions, inner) = {};
  TEFLOW_ARG(std::vector<InnerOptions>, list) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, weight, "term weight");
    TEFLOW_FIELD(v, iterations, "refinement iterations");
    TEFLOW_FIELD(v, enabled, "switch");
    v.Choice("mode", mode_, {"internal", "external", "both"}, "candidate pool");
    TEFLOW_FIELD(v, voxel_size, "voxel edge lengths (m)");
    TEFLOW_FIELD(v, inner, "nested options");
    TEFLOW_FIELD(v, list, "list of nested options");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, weight_ >= 0, weight, "weight >= 0");
    TEFLOW_REQUIRE(c, iterations_ >= 1, iterations, "iterations >= 1");
  }
};

ConfigNode Yaml(const std::string& text) {
  ConfigNode n = ParseYaml(text, "opts.yaml");
  n.SetPaths("model.options");
  return n;
}

std::string ErrorOf(const std::string& yaml) {
  return test::ErrorOf([&] { OptionsFromConfig<DemoOptions>(Yaml(yaml)); });
}

TEST(Options, DefaultsComeFromTheStructAndSettersChain) {
  const DemoOptions d = OptionsFromConfig<DemoOptions>(ConfigNode());
  EXPECT_DOUBLE_EQ(d.weight(), 1.0);
  EXPECT_EQ(d.mode(), "both");
  EXPECT_EQ(d.inner().k(), 5);
  const DemoOptions c = DemoOptions().weight(0.5).mode("internal");
  EXPECT_DOUBLE_EQ(c.weight(), 0.5);
  EXPECT_EQ(c.mode(), "internal");
}

TEST(Options, ValuesAreReadWithTheirTypes) {
  const DemoOptions d = OptionsFromConfig<DemoOptions>(Yaml(
      "{weight: 0.25, iterations: 8, enabled: false, mode: external, voxel_size: [0.2, 0.2, 6],"
      " inner: {k: 3}, list: [{k: 1}, {}]}"));
  EXPECT_DOUBLE_EQ(d.weight(), 0.25);
  EXPECT_EQ(d.iterations(), 8);
  EXPECT_FALSE(d.enabled());
  EXPECT_EQ(d.mode(), "external");
  EXPECT_EQ(d.voxel_size(), (std::vector<double>{0.2, 0.2, 6}));
  EXPECT_EQ(d.inner().k(), 3);
  ASSERT_EQ(d.list().size(), 2u);
  EXPECT_EQ(d.list()[1].k(), 5);
}

TEST(Options, UnknownKeysAreRejectedWithTheAcceptedOnes) {
  const std::string e = ErrorOf("{weigth: 1}");
  EXPECT_NE(
      e.find("opts.yaml:1:10: model.options.weigth: unknown key 'weigth' (did you mean 'weight'?)"),
      std::string::npos)
      << e;
  EXPECT_NE(e.find("weight, iterations, enabled, mode, voxel_size, inner, list"), std::string::npos)
      << e;
  EXPECT_NE(ErrorOf("{inner: {kk: 1}}").find("model.options.inner.kk: unknown key"),
            std::string::npos);
}

TEST(Options, WrongTypesNameTheValueAndWhatIsExpected) {
  EXPECT_NE(ErrorOf("{iterations: 2.5}")
                .find("opts.yaml:1:14: model.options.iterations = '2.5': expected an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{enabled: yes}").find("expected a boolean"), std::string::npos);
  EXPECT_NE(ErrorOf("{voxel_size: 0.2}").find("model.options.voxel_size = 0.2: expected a list"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{voxel_size: [0.2, a]}")
                .find("model.options.voxel_size[1] = 'a': expected a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2]").find("expected a map of options"), std::string::npos);
  EXPECT_NE(ErrorOf("{iterations: 99999999999}").find("expected a 32-bit integer"),
            std::string::npos);
}

TEST(Options, ChoicesListTheAcceptedValues) {
  const std::string e = ErrorOf("{mode: externl}");
  EXPECT_NE(
      e.find("model.options.mode = 'externl': not an accepted value (did you mean 'external'?); "
             "accepted: internal, external, both"),
      std::string::npos)
      << e;
}

TEST(Options, ConstraintsAreReportedCeresStyleAllAtOnce) {
  const std::string e = ErrorOf("{weight: -1, iterations: 0}");
  EXPECT_NE(e.find("model.options: invalid configuration."), std::string::npos) << e;
  EXPECT_NE(e.find("weight = -1. Violated constraint: weight >= 0"), std::string::npos) << e;
  EXPECT_NE(e.find("iterations = 0. Violated constraint: iterations >= 1"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("{inner: {k: 0}}").find("k = 0. Violated constraint: k > 0"),
            std::string::npos);
  // Each violation points at its key (file:line:column and path), not only at the map it is in.
  EXPECT_NE(e.find("opts.yaml:1:10: model.options.weight = -1. Violated constraint"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("opts.yaml:1:26: model.options.iterations = 0. Violated constraint"),
            std::string::npos)
      << e;
}

TEST(Options, ToConfigWritesEveryFieldAndRoundTrips) {
  const DemoOptions d = DemoOptions().weight(0.002).mode("internal");
  const ConfigNode written = OptionsToConfig(d);
  EXPECT_EQ(written.At("weight").text(), "0.002");
  EXPECT_EQ(written.At("voxel_size").ToFlow(), "[0.15, 0.15, 0.15]");
  const DemoOptions back = OptionsFromConfig<DemoOptions>(ParseYaml(written.ToYaml(), "w.yaml"));
  EXPECT_DOUBLE_EQ(back.weight(), 0.002);
  EXPECT_EQ(back.mode(), "internal");
}

TEST(Options, DescribeListsKeyTypeDefaultAndDoc) {
  const auto docs = DescribeOptions<DemoOptions>();
  ASSERT_EQ(docs.size(), 7u);
  EXPECT_EQ(docs[0].key, "weight");
  EXPECT_EQ(docs[0].type, "number");
  EXPECT_EQ(docs[0].default_value, "1.0");
  EXPECT_EQ(docs[3].type, "one of: internal, external, both");
  EXPECT_EQ(docs[4].type, "list of number");
  EXPECT_EQ(docs[5].type, "map");
}

enum class Pool { kInternal, kExternal, kBoth };
TEFLOW_ENUM_NAMES(Pool,
                  {Pool::kInternal, "internal"},
                  {Pool::kExternal, "external"},
                  {Pool::kBoth, "both"})

struct EnumOptions {
  TEFLOW_ARG(Pool, pool) = Pool::kBoth;
  template <class V>
  void Visit(V& v) {
    TEFLOW_ENUM(v, pool, "candidate pool");
  }
};

TEST(Options, EnumsAreReadWrittenAndDocumentedByTheirNames) {
  EXPECT_EQ(OptionsFromConfig<EnumOptions>(ConfigNode()).pool(), Pool::kBoth);
  EXPECT_EQ(OptionsFromConfig<EnumOptions>(Yaml("{pool: external}")).pool(), Pool::kExternal);
  const std::string e =
      test::ErrorOf([] { OptionsFromConfig<EnumOptions>(Yaml("{pool: externl}")); });
  EXPECT_NE(
      e.find("model.options.pool = 'externl': not an accepted value (did you mean 'external'?); "
             "accepted: internal, external, both"),
      std::string::npos)
      << e;
  EXPECT_NE(test::ErrorOf([] { OptionsFromConfig<EnumOptions>(Yaml("{pool: 2}")); }).find("pool"),
            std::string::npos);
  const ConfigNode written = OptionsToConfig(EnumOptions().pool(Pool::kInternal));
  EXPECT_EQ(written.At("pool").AsString(), "internal");
  EXPECT_EQ(OptionsFromConfig<EnumOptions>(ParseYaml(written.ToYaml(), "w.yaml")).pool(),
            Pool::kInternal);
  const auto docs = DescribeOptions<EnumOptions>();
  ASSERT_EQ(docs.size(), 1u);
  EXPECT_EQ(docs[0].type, "one of: internal, external, both");
  EXPECT_EQ(docs[0].default_value, "both");
}

TEST(Options, EnumNamesConvertBothWays) {
  EXPECT_STREQ(EnumName(Pool::kExternal), "external");
  EXPECT_STREQ(EnumName(static_cast<Pool>(7)), "?");
  EXPECT_EQ(EnumNames<Pool>(), (std::vector<std::string>{"internal", "external", "both"}));
  Pool p = Pool::kBoth;
  EXPECT_TRUE(EnumFromName("internal", &p));
  EXPECT_EQ(p, Pool::kInternal);
  EXPECT_FALSE(EnumFromName("Internal", &p));  // names are exact
  EXPECT_EQ(p, Pool::kInternal);
}

}  // namespace
}  // namespace teflow
