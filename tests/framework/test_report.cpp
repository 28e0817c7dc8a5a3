// The experiment report: our numbers beside the paper's, the change against the reference row, a
// failed variant without numbers, CSV/JSON, and reading the metrics back from an eval.json.
#include <cmath>

#include <gtest/gtest.h>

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
  v.config.experiment(ExperimentMeta().name("demo").title("Demo table").paper_table("tab:demo").reference_variant("both").columns(
      {ReportColumn().key("m.mean").label("Mean"), ReportColumn().key("m.car").label("CAR")}));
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
  const ExperimentReport rep = BuildReport(Plan(), {Result("internal", 2.0, 0.5), Result("both", 1.0, 0.25), failed});
  EXPECT_NE(rep.markdown.find("# Demo table"), std::string::npos) << rep.markdown;
  EXPECT_NE(rep.markdown.find("| Mean (ours) | Mean (paper) | CAR (ours) | CAR (paper) | Mean vs both (ours / paper) |"),
            std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("| internal | 2.000 | 0.500 | 0.500 | 0.200 | +100.0 % / +100.0 % | 12 |"), std::string::npos)
      << rep.markdown;
  EXPECT_NE(rep.markdown.find("| both | 1.000 | 0.250 | 0.500 | 0.200 | +0.0 % / +0.0 % |"), std::string::npos);
  EXPECT_NE(rep.markdown.find("| broken (failed) | – | – | – | – | – / – |"), std::string::npos) << rep.markdown;
  EXPECT_NE(rep.csv.find("variant,status,steps,train_seconds,eval_seconds,m.mean,m.mean.paper,m.car,m.car.paper\n"),
            std::string::npos)
      << rep.csv;
  EXPECT_NE(rep.csv.find("internal,ok,12,0,0,2,0.5,0.5,0.2\n"), std::string::npos) << rep.csv;
  EXPECT_NE(rep.json.find("{\"name\": \"broken\", \"ok\": false"), std::string::npos) << rep.json;
  EXPECT_NE(rep.json.find("\"ours\": {\"m.mean\": 2, \"m.car\": 0.5}"), std::string::npos) << rep.json;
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
