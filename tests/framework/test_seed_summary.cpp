// teflow seeds: runs of one experiment read from report.json files, mean and sample sd by hand, the
// paper's orderings held or not by the stated rule, headings from the differing path component,
// a run made of several partial reports ('+'), --only's selection and order, and the errors for a
// missing file, a file that is not a report, reports of two experiments or profiles, and a variant
// given twice in one run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/run/seed_summary.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// A report.json as teflow-run writes it (the fields the summary reads), for ablate_pool's three
// rows.
std::string Report(const std::string& experiment,
                   double internal,
                   double external,
                   const std::string& both) {
  return "{\"experiment\": \"" + experiment + "\", \"variants\": [" +
         "{\"name\": \"internal_only\", \"ok\": true, \"ours\": {\"m\": " +
         std::to_string(internal) + "}, \"paper\": {\"m\": 0.455}}," +
         "{\"name\": \"external_only\", \"ok\": true, \"ours\": {\"m\": " +
         std::to_string(external) + "}, \"paper\": {\"m\": 0.321}}," +
         "{\"name\": \"both\", \"ok\": true, \"ours\": {\"m\": " + both +
         "}, \"paper\": {\"m\": 0.265}}," +
         "{\"name\": \"extra\", \"ok\": true, \"ours\": {\"m\": 0.5}, \"paper\": {\"m\": null}}]}";
}

struct SeedSummaryTest : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("teflow-seeds-" + std::to_string(::getpid()));
  void SetUp() override { fs::remove_all(dir); }
  void TearDown() override { fs::remove_all(dir); }
  std::string Write(const std::string& run, const std::string& text) {
    const fs::path f = dir / run / "ablate_pool" / "report.json";
    fs::create_directories(f.parent_path());
    WriteFileAtomically(f.string(), text);
    return f.string();
  }
};

TEST_F(SeedSummaryTest, MeansSdsAndOrderingsByHand) {
  const std::vector<std::string> files = {Write("seed-1", Report("ablate_pool", 1.0, 0.9, "0.5")),
                                          Write("seed-2", Report("ablate_pool", 1.2, 0.7, "0.6")),
                                          Write("seed-3", Report("ablate_pool", 1.1, 0.8, "0.7"))};
  const SeedSummary s = SummarizeReports(files, "m");
  EXPECT_EQ(s.experiment, "ablate_pool");
  ASSERT_EQ(s.runs, (std::vector<std::string>{"seed-1", "seed-2", "seed-3"}));
  ASSERT_EQ(s.variants.size(), 4u);
  // internal: 1.0, 1.2, 1.1 -> mean 1.1, sd sqrt((0.01 + 0.01 + 0) / 2) = 0.1.
  EXPECT_NEAR(s.variants[0].mean, 1.1, 1e-12);
  EXPECT_NEAR(s.variants[0].sd, 0.1, 1e-12);
  EXPECT_NEAR(s.variants[1].mean, 0.8, 1e-12);
  EXPECT_NEAR(s.variants[2].mean, 0.6, 1e-12);
  EXPECT_TRUE(std::isnan(s.variants[3].paper));
  // Paper: both (0.265) < external (0.321) < internal (0.455): three orderings.
  ASSERT_EQ(s.orderings.size(), 3u);
  EXPECT_EQ(s.judged, 3);
  for (const SeedOrdering& o : s.orderings) {
    // Every gap is 0.2 or 0.5 and every sd 0.1: all held.
    EXPECT_TRUE(o.held) << o.better << " < " << o.worse;
  }
  EXPECT_EQ(s.held, 3);
  const std::string md = SeedSummaryMarkdown(s);
  EXPECT_NE(md.find("| internal_only | 1.000 | 1.200 | 1.100 | 1.100 ± 0.100 | 0.455 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- both < external_only: held (gap 0.200, larger sd 0.100)"), std::string::npos)
      << md;
  EXPECT_NE(md.find("Held: 3 of 3"), std::string::npos) << md;
}

TEST_F(SeedSummaryTest, AGapWithinTheSpreadOrTheWrongOrderIsNotHeld) {
  const std::vector<std::string> files = {Write("a", Report("ablate_pool", 1.0, 0.9, "1.10")),
                                          Write("b", Report("ablate_pool", 1.0, 0.7, "0.80"))};
  const SeedSummary s = SummarizeReports(files, "m");
  // external 0.9, 0.7: mean 0.8, sd 0.1414; internal 1.0, 1.0: sd 0; both 1.1, 0.8: mean 0.95, sd
  // 0.2121.
  int checked = 0;
  for (const SeedOrdering& o : s.orderings) {
    if (o.better == "external_only" && o.worse == "internal_only") {
      EXPECT_NEAR(o.gap, 0.2, 1e-12);
      EXPECT_NEAR(o.larger_sd, std::sqrt(0.02), 1e-12);
      EXPECT_TRUE(o.held);  // 0.2 > 0.1414
      ++checked;
    }
    if (o.better == "both" && o.worse == "external_only") {
      EXPECT_FALSE(o.held);  // 0.95 > 0.8: the wrong order
      ++checked;
    }
    if (o.better == "both" && o.worse == "internal_only") {
      EXPECT_NEAR(o.gap, 0.05, 1e-12);
      EXPECT_FALSE(o.held);  // ordered, but 0.05 < 0.2121
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3);
  EXPECT_EQ(s.held, 1);
}

TEST_F(SeedSummaryTest, AFailedRunIsNoValueAndOneRunHasZeroSd) {
  std::string failed = Report("ablate_pool", 1.0, 0.9, "0.5");
  failed.replace(failed.find("\"name\": \"both\", \"ok\": true"),
                 std::string("\"name\": \"both\", \"ok\": true").size(),
                 "\"name\": \"both\", \"ok\": false");
  const SeedSummary s = SummarizeReports(
      {Write("x", Report("ablate_pool", 1.0, 0.9, "0.5")), Write("y", failed)}, "m");
  EXPECT_EQ(s.variants[2].runs, 1);
  EXPECT_EQ(s.judged, 1);  // only external < internal; the two with `both` lack a value
  EXPECT_NE(SeedSummaryMarkdown(s).find("no value"), std::string::npos);
  const SeedSummary one =
      SummarizeReports({Write("z", Report("ablate_pool", 1.0, 0.9, "0.5"))}, "m");
  EXPECT_EQ(one.runs, (std::vector<std::string>{"ablate_pool"}));
  EXPECT_EQ(one.variants[0].sd, 0.0);
  EXPECT_EQ(one.held, 3);
}

// One run judged against a given noise sd: internal 1.0, external 0.9, both 0.5 (paper: both <
// external < internal). Gaps 0.1 (external < internal), 0.5 (both < internal), 0.4 (both <
// external); with noise 0.3 only the two gaps above 0.3 hold. A variant with several runs keeps
// its own sd.
TEST_F(SeedSummaryTest, OneRunIsJudgedAgainstTheGivenNoiseSd) {
  const std::string z = Write("z", Report("ablate_pool", 1.0, 0.9, "0.5"));
  const SeedSummary s = SummarizeReports({z}, "m", 0.3);
  ASSERT_EQ(s.orderings.size(), 3u);
  for (const SeedOrdering& o : s.orderings) {
    EXPECT_NEAR(o.larger_sd, 0.3, 1e-12);
    EXPECT_EQ(o.held, o.gap > 0.3) << o.better << " < " << o.worse << " gap " << o.gap;
  }
  EXPECT_EQ(s.held, 2);
  const std::string md = SeedSummaryMarkdown(s);
  EXPECT_NE(md.find("- external_only < internal_only: not held (gap 0.100, larger sd 0.300)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("judged against the given noise sd, 0.300"), std::string::npos) << md;
  // Three runs: the variants' own sds (0.1 each, as in MeansSdsAndOrderingsByHand), not the noise.
  const SeedSummary three = SummarizeReports({Write("s1", Report("ablate_pool", 1.0, 0.9, "0.5")),
                                              Write("s2", Report("ablate_pool", 1.2, 0.7, "0.6")),
                                              Write("s3", Report("ablate_pool", 1.1, 0.8, "0.7"))},
                                             "m",
                                             0.3);
  for (const SeedOrdering& o : three.orderings) EXPECT_NEAR(o.larger_sd, 0.1, 1e-12);
  EXPECT_EQ(SeedSummaryMarkdown(three).find("noise sd"), std::string::npos);
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({z}, "m", -0.1);
            }).find("--noise-sd -0.100000: expected a standard deviation >= 0"),
            std::string::npos);
}

// One variant's report, as `teflow-run --only NAME` writes it.
std::string OneVariant(const std::string& name, double value, double paper, const char* profile) {
  return "{\"experiment\": \"ablate_pool\", \"profile\": \"" + std::string(profile) +
         "\", \"variants\": [{\"name\": \"" + name +
         "\", \"ok\": true, \"ours\": {\"m\": " + std::to_string(value) +
         "}, \"paper\": {\"m\": " + std::to_string(paper) + "}}]}";
}

TEST_F(SeedSummaryTest, ARunInPartsIsOneRun) {
  // Seed 1 in one call; seed 2 in two calls (external_only alone, then both): joined with '+'.
  const std::string whole = Write("seed-1", Report("ablate_pool", 1.0, 0.9, "0.5"));
  const std::string ext = Write("ext-2", OneVariant("external_only", 0.7, 0.321, ""));
  const std::string both = Write("both-2", OneVariant("both", 0.6, 0.265, ""));
  const SeedSummary s = SummarizeReports({whole, ext + "+" + both}, "m");
  ASSERT_EQ(s.runs, (std::vector<std::string>{"seed-1", "ext-2"}));
  ASSERT_EQ(s.variants.size(), 4u);
  EXPECT_EQ(s.variants[1].name, "external_only");
  EXPECT_NEAR(s.variants[1].mean, 0.8, 1e-12);  // (0.9 + 0.7) / 2
  EXPECT_NEAR(s.variants[2].mean, 0.55, 1e-12);
  EXPECT_EQ(s.variants[0].runs, 1);  // internal_only: no value in run 2
  EXPECT_TRUE(std::isnan(s.variants[0].values[1]));
  // both < external_only: gap 0.25; sds sqrt(0.02) = 0.141 and sqrt(0.005) = 0.071.
  for (const SeedOrdering& o : s.orderings)
    if (o.better == "both" && o.worse == "external_only") {
      EXPECT_TRUE(o.judged);
      EXPECT_NEAR(o.gap, 0.25, 1e-12);
      EXPECT_NEAR(o.larger_sd, std::sqrt(0.02), 1e-12);
      EXPECT_TRUE(o.held);
    }
  // A file whose own path has a '+' is that file, not two parts.
  const std::string plus = Write("seed+3", Report("ablate_pool", 1.0, 0.9, "0.5"));
  EXPECT_EQ(SummarizeReports({plus}, "m").variants.size(), 4u);
  // The same parts in the other order: the variants come in order of first appearance.
  const SeedSummary swapped = SummarizeReports({both + "+" + ext}, "m");
  ASSERT_EQ(swapped.variants.size(), 2u);
  EXPECT_EQ(swapped.variants[0].name, "both");
}

TEST_F(SeedSummaryTest, OnlySelectsAndOrdersTheVariants) {
  const std::vector<std::string> files = {Write("seed-1", Report("ablate_pool", 1.0, 0.9, "0.5")),
                                          Write("seed-2", Report("ablate_pool", 1.2, 0.7, "0.6"))};
  const SeedSummary s = SummarizeReports(files, "m", 0, {"both", "internal_only"});
  ASSERT_EQ(s.variants.size(), 2u);
  EXPECT_EQ(s.variants[0].name, "both");
  EXPECT_EQ(s.variants[1].name, "internal_only");
  ASSERT_EQ(s.orderings.size(), 1u);  // external_only's two orderings are not listed
  EXPECT_EQ(s.orderings[0].better, "both");
  EXPECT_NE(test::ErrorOf<ConfigError>([&] { SummarizeReports(files, "m", 0, {"bothh"}); })
                .find("--only bothh: no such variant in the reports (they have: internal_only, "
                      "external_only, both, extra)"),
            std::string::npos);
}

TEST_F(SeedSummaryTest, APartsRunRefusesDuplicatesAndMixedProfiles) {
  const std::string a = Write("a", OneVariant("both", 0.6, 0.265, "cpu"));
  const std::string b = Write("b", OneVariant("both", 0.7, 0.265, "cpu"));
  const std::string c = Write("c", OneVariant("external_only", 0.7, 0.321, "smoke"));
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({a + "+" + b}, "m");
            }).find(": variant 'both' is also in " + a + " of the same run"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({a + "+" + c}, "m");
            }).find(c + ": profile 'smoke', not 'cpu' like " + a + " in the same run"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({a, c}, "m");
            }).find("runs of different profiles do not compare"),
            std::string::npos);
  EXPECT_NE(
      test::ErrorOf<ConfigError>([&] { SummarizeReports({a + "+"}, "m"); }).find("an empty part"),
      std::string::npos);
}

TEST_F(SeedSummaryTest, ClearErrors) {
  const std::string a = Write("a", Report("ablate_pool", 1.0, 0.9, "0.5"));
  const std::string b = Write("b", Report("ablate_frames", 1.0, 0.9, "0.5"));
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({a, b}, "m");
            }).find("experiment 'ablate_frames', not 'ablate_pool'"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({(dir / "nope.json").string()}, "m");
            }).find("no such report"),
            std::string::npos);
  const std::string junk = Write("c", "{\"values\": {}}");
  EXPECT_NE(test::ErrorOf<ConfigError>([&] {
              SummarizeReports({junk}, "m");
            }).find("not a teflow-run report.json"),
            std::string::npos);
  EXPECT_NE(
      test::ErrorOf<ConfigError>([&] { SummarizeReports({}, "m"); }).find("no report.json given"),
      std::string::npos);
}

}  // namespace
}  // namespace teflow
