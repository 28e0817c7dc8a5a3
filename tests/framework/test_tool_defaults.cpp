// The plugins the tools use when none is named come from experiments/base/tool_defaults.yaml
// (teflow/run/tool_defaults.hpp), not from code.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "teflow/core/error.hpp"
#include "teflow/run/tool_defaults.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

std::vector<std::string> Names(const std::vector<MetricRequest>& metrics) {
  std::vector<std::string> out;
  for (const MetricRequest& m : metrics) out.push_back(m.name);
  return out;
}

TEST(ToolDefaults, TheShippedFileNamesTheMetricsAndTheLabelChain) {
  const ToolDefaults& d = LoadToolDefaults();
  EXPECT_NE(d.file.find("experiments/base/tool_defaults.yaml"), std::string::npos) << d.file;
  EXPECT_EQ(Names(d.metrics),
            (std::vector<std::string>{"threeway_epe", "bucketed_epe", "range_epe"}));
  ASSERT_EQ(d.label_chain.size(), 2u);
  EXPECT_EQ(d.label_chain[0].name(), "dufomap");
  EXPECT_EQ(d.label_chain[1].name(), "hdbscan");
}

TEST(ToolDefaults, AnotherFolderOfExperimentsComesFirst) {
  ::setenv("TEFLOW_EXPERIMENTS", "/elsewhere", 1);
  const std::vector<std::string> path = ToolDefaultsSearchPath();
  ::unsetenv("TEFLOW_EXPERIMENTS");
  ASSERT_GE(path.size(), 2u);
  EXPECT_EQ(path.front(), "/elsewhere/base/tool_defaults.yaml");
  EXPECT_NE(path.back().find("experiments/base/tool_defaults.yaml"), std::string::npos);
}

TEST(ToolDefaults, AFileOfOnesOwnIsReadAndCheckedLikeAnExperiment) {
  const auto dir = test::TempDir("tool_defaults");
  const auto write = [&](const std::string& text) {
    std::ofstream(dir / "d.yaml") << text;
    return (dir / "d.yaml").string();
  };
  const ToolDefaults d = ReadToolDefaults(
      write("eval: {metrics: [{name: threeway_epe, options: {averaging: whole_set}}]}\n"
            "labels: {chain: [{name: ground_truth}]}\n"));
  EXPECT_EQ(Names(d.metrics), (std::vector<std::string>{"threeway_epe"}));
  EXPECT_EQ(d.metrics[0].options.At("averaging").AsString(), "whole_set");
  EXPECT_EQ(d.label_chain[0].name(), "ground_truth");
  EXPECT_NE(test::ErrorOf([&] {
              ReadToolDefaults(write("eval: {metrics: []}\nlabels: {chain: [{name: a}]}\n"));
            }).find("at least one metric plugin"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([&] {
              ReadToolDefaults(write("evaluation: {}\n"));
            }).find("unknown key 'evaluation'"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace teflow
