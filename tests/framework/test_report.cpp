// The experiment report: our numbers beside the paper's, the change against the reference row, a
// failed variant without numbers, CSV/JSON, and reading the metrics back from an eval.json.
#include <gtest/gtest.h>

#include <cmath>

#include "teflow/core/config_loader.hpp"
#include "teflow/eval/evaluator.hpp"
#include "teflow/run/report.hpp"

namespace {

using namespace teflow;

ExperimentPlan Plan() {
  ExperimentPlan plan;
  plan.profile = "cpu";
  VariantPlan v;
  v.name = "both";
  v.config.experiment(ExperimentMeta()
                          .name("demo")
                          .title("Demo table")
                          .paper_table("tab:demo")
                          .reference_variant("both")
                          .columns({ReportColumn().key("m.mean").label("Mean"),
                                    ReportColumn().key("m.car").label("CAR")}));
  plan.variants.push_back(v);
  return plan;
}

VariantResult Result(const std::string& name, double mean, double paper_mean) {
  VariantResult r;
  r.name = name;
  r.values = {{"m.mean", mean}, {"m.car", 0.5}};
  r.paper = ParseYaml("{m.mean: " + std::to_string(paper_mean) + ", m.car: 0.2}", "paper");
  r.steps = 12;
  return r;
}

TEST(Report, OursBesideThePaperWithTheChangeToTheReferenceRow) {
  VariantResult failed;
  failed.name = "broken";
  failed.status = "failed";
  const ExperimentReport rep =
      BuildReport(Plan(), {Result("internal", 2.0, 0.5), Result("both", 1.0, 0.25), failed});
  EXPECT_NE(rep.markdown.find("# Demo table"), std::string::npos) << rep.markdown;
  EXPECT_NE(rep.markdown.find("| Mean (ours) | Mean (paper) | CAR (ours) | CAR (paper) | Mean vs "
                              "both (ours / paper) |"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find(
                "| internal | 2.000 | 0.500 | 0.500 | 0.200 | +100.0 % / +100.0 % | – | – | 12 |"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("| both | 1.000 | 0.250 | 0.500 | 0.200 | +0.0 % / +0.0 % |"),
            std::string::npos);
  EXPECT_NE(rep.markdown.find("| broken (failed) | – | – | – | – | – / – |"), std::string::npos)
      << rep.markdown;
  EXPECT_NE(
      rep.csv.find(
          "variant,status,steps,train_seconds,eval_seconds,m.mean,m.mean.paper,m.car,m.car.paper,"),
      std::string::npos)
      << rep.csv;
  EXPECT_NE(rep.csv.find("internal,ok,12,0,0,2,0.5,0.5,0.2,"), std::string::npos) << rep.csv;
  EXPECT_EQ(rep.markdown.find("†"), std::string::npos);  // no oracle row
  EXPECT_NE(rep.json.find("{\"name\": \"broken\", \"ok\": false"), std::string::npos) << rep.json;
  EXPECT_NE(rep.json.find("\"ours\": {\"m.mean\": 2, \"m.car\": 0.5}"), std::string::npos)
      << rep.json;
}

// Target quality: two columns of the first table, the whole second table, notes, and oracle rows
// marked with † and named.
TEST(Report, TargetQualityColumnsAndOracleRowsAreMarked) {
  VariantResult supervised = Result("supervised", 0.3, 0.1);
  supervised.oracle = {"supervisor/deflow"};
  supervised.targets_note = "supervisor/deflow is an oracle";
  VariantResult measured = Result("both", 1.0, 0.25);
  measured.targets = {{"targets.epe_median", 0.157},
                      {"targets.moving", 733},
                      {"labels.dynamic_accuracy", 0.783},
                      {"targets.angle_median_deg", 9.5},
                      {"targets.f2f_change", 1.589},
                      {"targets.truth_f2f_change", 0.021}};
  const ExperimentReport rep = BuildReport(Plan(), {supervised, measured});
  EXPECT_NE(rep.markdown.find("| supervised † | 0.300 |"), std::string::npos) << rep.markdown;
  EXPECT_NE(
      rep.markdown.find(
          "† reads the ground truth (an oracle rung: a ceiling, not a self-supervised result): "
          "supervised (supervisor/deflow)"),
      std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("+0.0 % / +0.0 % | 0.157 | 78.3 % | 12 |"), std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("| both | 733 | 0.157 | – | 9.5° | – | – | 1.589 (0.021) |"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("* supervised: supervisor/deflow is an oracle"), std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.csv.find(",supervisor/deflow\n"), std::string::npos) << rep.csv;
  EXPECT_NE(rep.json.find("\"oracle\": [\"supervisor/deflow\"]"), std::string::npos) << rep.json;
  EXPECT_NE(rep.json.find("\"targets.epe_median\": 0.157"), std::string::npos) << rep.json;
}

TEST(Report, ReadsTheMetricsOfAnEvalJson) {
  EvalReport r;
  r.values = {{"a.b", 0.25}, {"a.c", std::nan("")}};
  const auto m = ReadMetricsJson(r.ToJson(), "eval.json");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m.at("a.b"), 0.25);
  EXPECT_TRUE(std::isnan(m.at("a.c")));
}

}  // namespace

TEST(Report, SaysWhereEachRowStandsAndWhichDataEachSplitCameFrom) {
  ExperimentPlan plan = Plan();
  plan.variants.front().config.data(
      DataSection().source("synth:cpu").train_scenes(16).val_scenes(6));
  VariantPlan real = plan.variants.front();
  real.name = "on_real";
  real.config.data(DataSection().source("synth:cpu").val("h5:/data/av2/val"));
  plan.variants.push_back(real);
  // Paper order: c (0.2) < b (0.3) < a (0.5); ours: b (0.8) < c (0.9) < a (1.0).
  const ExperimentReport rep =
      BuildReport(plan, {Result("a", 1.0, 0.5), Result("b", 0.8, 0.3), Result("c", 0.9, 0.2)});
  EXPECT_NE(rep.markdown.find("data: train: `synth:cpu`, 16 scenes; scored on the val split: "
                              "`synth:cpu`, 6 scenes; 40 frames per synthetic scene"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("Data of on_real: train: `synth:cpu`, 8 scenes; scored on the val "
                              "split: `h5:/data/av2/val`;"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("* a: 3 of 3 here (1.000), 3 of 3 in the paper (0.500): rank held"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(
      rep.markdown.find("* b: 1 of 3 here (0.800), 2 of 3 in the paper (0.300): rank not held"),
      std::string::npos)
      << rep.markdown;
  // c < b fails; c < a and b < a hold.
  EXPECT_NE(rep.markdown.find("The paper's orderings of these rows held by this run: 2 of 3."),
            std::string::npos)
      << rep.markdown;
}
