// ConfigNode, YAML loading with extends, overrides: every error names file:line:column and path.
#include <gtest/gtest.h>

#include <cmath>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

using test::ErrorOf;
using test::Fixture;

TEST(Config, ScalarsAreTypedStrictly) {
  ConfigNode n = ParseYaml("a: 3\nb: 2.5e-3\nc: true\nd: '7'\ne: hello\nf: -.inf\ng: 1.", "t.yaml");
  n.SetPaths();
  EXPECT_EQ(n.At("a").AsInt(), 3);
  EXPECT_DOUBLE_EQ(n.At("a").AsDouble(), 3.0);
  EXPECT_DOUBLE_EQ(n.At("b").AsDouble(), 2.5e-3);
  EXPECT_TRUE(n.At("c").AsBool());
  EXPECT_EQ(n.At("d").AsString(), "7");
  EXPECT_TRUE(std::isinf(n.At("f").AsDouble()));
  EXPECT_DOUBLE_EQ(n.At("g").AsDouble(), 1.0);
  // A quoted number is a string; a float is not an integer; "yes" is not a boolean.
  EXPECT_NE(ErrorOf([&] {
              n.At("d").AsInt();
            }).find("t.yaml:4:4: d = quoted string '7': expected an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { n.At("b").AsInt(); }).find("t.yaml:2:4: b"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { n.At("e").AsBool(); }).find("expected a boolean"), std::string::npos);
  EXPECT_NE(
      ErrorOf([&] { n.At("e").AsDouble(); }).find("t.yaml:5:4: e = 'hello': expected a number"),
      std::string::npos);
  EXPECT_NE(ErrorOf([&] { n.At("zz"); }).find("missing key 'zz'"), std::string::npos);
}

TEST(Config, PathsNameNestedKeysAndSequenceItems) {
  ConfigNode n = ParseYaml("eval:\n  metrics:\n    - name: x\n      options: {k: 1}\n", "m.yaml");
  n.SetPaths();
  const ConfigNode& k = n.At("eval").At("metrics").items()[0].At("options").At("k");
  EXPECT_EQ(k.path(), "eval.metrics[0].options.k");
  EXPECT_EQ(k.where().ToString(), "m.yaml:4:20");
}

TEST(Config, SyntaxErrorsGiveFileLineColumn) {
  const std::string e = ErrorOf([] { ParseYaml("a: [1, 2\nb: 3\n", "bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  EXPECT_NE(ErrorOf([] {
              ParseYaml("a: 1\na: 2\n", "dup.yaml");
            }).find("dup.yaml:2:1: key 'a' appears twice"),
            std::string::npos);
}

TEST(Config, DeepMergeMergesMapsAndReplacesEverythingElse) {
  ConfigNode base = ParseYaml("a: {x: 1, y: [1, 2]}\nb: 1\n", "base.yaml");
  ConfigNode over = ParseYaml("a: {y: [3], z: 4}\nc: 5\n", "over.yaml");
  ConfigNode m = DeepMerge(base, over);
  m.SetPaths();
  EXPECT_EQ(m.ToFlow(), "{a: {x: 1, y: [3], z: 4}, b: 1, c: 5}");
  EXPECT_EQ(m.At("a").At("x").where().file, "base.yaml");
  EXPECT_EQ(m.At("a").At("y").where().file, "over.yaml");
}

TEST(Config, ExtendsChainsDeepMergeInOrder) {
  ConfigNode n = LoadConfigFile(Fixture("extends_child.yaml"));
  // child overrides base_b which overrides base_a
  EXPECT_EQ(n.At("train").At("lr").AsDouble(), 0.5);     // child
  EXPECT_EQ(n.At("train").At("epochs").AsInt(), 7);      // base_b
  EXPECT_EQ(n.At("train").At("batch_size").AsInt(), 4);  // base_a
  EXPECT_FALSE(n.Has("extends"));
  EXPECT_NE(n.At("train").At("epochs").where().file.find("extends_base_b.yaml"), std::string::npos);
}

TEST(Config, ExtendsErrorsNameTheChain) {
  const std::string cycle = ErrorOf([] { LoadConfigFile(Fixture("extends_cycle_a.yaml")); });
  EXPECT_NE(cycle.find("'extends' cycle"), std::string::npos) << cycle;
  const std::string missing = ErrorOf([] { LoadConfigFile(Fixture("extends_missing.yaml")); });
  EXPECT_NE(missing.find("extends_missing.yaml:1:10: in extends: cannot read configuration file"),
            std::string::npos)
      << missing;
  EXPECT_NE(missing.find("no such file"), std::string::npos) << missing;
  EXPECT_NE(ErrorOf([] { LoadConfigFile("/nonexistent/x.yaml"); }).find("no such file"),
            std::string::npos);
}

TEST(Config, OverridesAreTypedYamlValues) {
  ConfigNode root = ParseYaml("train: {lr: 0.1, epochs: 3}\n", "x.yaml");
  ApplyOverride(root, ParseOverride("train.lr=2e-3"));
  ApplyOverride(root, ParseOverride("data.range=[-38.4, 38.4]"));
  ApplyOverride(root, ParseOverride("model.options={a: 1, b: x}"));
  EXPECT_DOUBLE_EQ(root.At("train").At("lr").AsDouble(), 2e-3);
  EXPECT_EQ(root.At("train").At("epochs").AsInt(), 3);
  EXPECT_EQ(root.At("data").At("range").items()[0].AsDouble(), -38.4);
  EXPECT_EQ(root.At("model").At("options").At("b").AsString(), "x");
  EXPECT_EQ(root.At("train").At("lr").where().ToString(), "--set train.lr=2e-3");
  EXPECT_EQ(root.At("train").At("lr").path(), "train.lr");
}

TEST(Config, BadOverridesAreRejectedWithTheArgument) {
  EXPECT_NE(ErrorOf([] { ParseOverride("train.lr"); }).find("--set train.lr: expected KEY=VALUE"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseOverride("train..lr=1"); }).find("not a valid key path"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseOverride("train.lr="); }).find("empty value"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseOverride("a=[1, 2"); }).find("YAML syntax error"), std::string::npos);
  ConfigNode root = ParseYaml("train: 3\n", "x.yaml");
  EXPECT_NE(ErrorOf([&] {
              ApplyOverride(root, ParseOverride("train.lr=1"));
            }).find("'train' is a scalar, not a map"),
            std::string::npos);
}

TEST(Config, SequenceIndexPaths) {
  ConfigNode root = ParseYaml("eval: {metrics: [{name: a}, {name: b}]}\n", "x.yaml");
  ApplyOverride(root, ParseOverride("eval.metrics[1].name=c"));
  EXPECT_EQ(FindAtPath(root, "eval.metrics[1].name")->AsString(), "c");
  EXPECT_NE(ErrorOf([&] {
              ApplyOverride(root, ParseOverride("eval.metrics[5].name=c"));
            }).find("has no item [5] (it has 2)"),
            std::string::npos);
}

TEST(Config, ToYamlRoundTrips) {
  ConfigNode n = ParseYaml(
      "a: 1\nb: {c: [1, 2], d: 'x: y'}\nlist:\n  - name: m\n    options: {k: 2}\n  - plain\nempty: "
      "{}\n",
      "r.yaml");
  ConfigNode again = ParseYaml(n.ToYaml(), "again.yaml");
  EXPECT_EQ(n.ToFlow(), again.ToFlow());
}

}  // namespace
}  // namespace teflow
