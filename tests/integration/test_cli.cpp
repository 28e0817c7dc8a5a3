// The apps as a user runs them: teflow-run on the shipped experiment, misspelled plugins, bad
// values, `teflow plugins`, and resuming a killed run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "teflow/core/files.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/run/report.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string output;  // stdout and stderr together
};

Result RunCommand(const std::string& command) {
  std::string output;
  std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

std::string Shipped() { return std::string(TEFLOW_SOURCE_DIR) + "/experiments/ablate_pool.yaml"; }

fs::path TempDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("teflow_test_cli_" + name + "_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// Every metric of `a` in `b` within `tolerance`, and no other; the runtime values (wall time)
// aside. How two metric maps are compared: |a − b| ≤ absolute + relative·|a| for every key of `a`
// but the wall times (runtime.*); NaN only equals NaN; `b` must hold the same keys unless
// `b_may_hold_more`.
struct MetricMatch {
  double absolute = 0;
  double relative = 0;
  bool b_may_hold_more = false;
  std::string where;  // appended to each failure
};

void ExpectSameMetrics(const std::map<std::string, double>& a,
                       const std::map<std::string, double>& b,
                       const MetricMatch& match) {
  std::size_t compared = 0;
  for (const auto& [key, value] : a) {
    if (key.rfind("runtime.", 0) == 0) continue;  // wall times of the evaluation: never equal
    const auto it = b.find(key);
    if (it == b.end()) {
      ADD_FAILURE() << key << " missing" << match.where;
      continue;
    }
    if (std::isnan(value)) {
      EXPECT_TRUE(std::isnan(it->second)) << key << match.where;
    } else {
      EXPECT_NEAR(it->second, value, match.absolute + match.relative * std::abs(value))
          << key << match.where;
    }
    ++compared;
  }
  EXPECT_GT(compared, 5u) << match.where;
  if (!match.b_may_hold_more) {
    EXPECT_EQ(a.size(), b.size()) << match.where;
  }
}

std::string Write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path file = dir / name;
  std::ofstream(file) << text;
  return file.string();
}

TEST(Cli, DryRunOfTheShippedExperimentWorksForEveryProfile) {
  for (const char* profile : {"smoke", "cpu", "paper"}) {
    const Result r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
                                " --dry-run --profile " + profile);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("Experiment ablate_pool: Ablation of the candidate pool"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(std::string("profile  ") + profile), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("paper    table tab:candidate_pool"), std::string::npos);
    EXPECT_NE(r.output.find("== variant 1/3: internal_only =="), std::string::npos);
    EXPECT_NE(r.output.find("== variant 3/3: both =="), std::string::npos);
    EXPECT_NE(r.output.find("candidate_pool: internal"), std::string::npos);
    EXPECT_NE(r.output.find("candidate_pool: external"), std::string::npos);
    EXPECT_NE(r.output.find("Mean 0.455 CAR 0.232 OTHER 0.481 PED. 0.505 VRU 0.601"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("segmenter/dufomap"), std::string::npos);
    EXPECT_NE(r.output.find("backbone/deltaflow"), std::string::npos);
  }
  const Result smoke =
      RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --dry-run --profile smoke");
  EXPECT_NE(smoke.output.find("data        synth:smoke (2 train + 1 val scenes x 8 frames"),
            std::string::npos)
      << smoke.output;
  const Result paper =
      RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --dry-run --profile paper");
  EXPECT_NE(paper.output.find("15 epochs, batch 20, adam lr 0.002, step lr x0.5 every 9 epochs"),
            std::string::npos)
      << paper.output;
}

// --nproc 2: two ranks on loopback train each step on 2 x batch_size windows; rank 0 alone prints,
// writes and reports (the data-parallel arithmetic itself: tests/dist/test_distributed.cpp).
TEST(Cli, NprocTwoTrainsOnTwoRanksAndRankZeroReports) {
  const fs::path dir = TempDir("nproc");
  const std::string command =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --nproc 2 --set runtime.output_dir=" + (dir / "runs").string() +
      " --set data.cache_dir=" + (dir / "cache").string();
  const Result r = RunCommand(command);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("--nproc 2: ranks 0..1 started on 127.0.0.1:"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("data-parallel: rank 0 of 2 (torchrun variables)"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("data-parallel: rank 1 of 2"), std::string::npos)
      << "rank 1 logs warnings only\n"
      << r.output;
  EXPECT_NE(
      r.output.find(
          "stage labels: 2 train scene(s), 2 labelled by 2 ranks (1 by rank 0), 0 from cache"),
      std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage train: both: 4 steps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| both | "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" epoch(s), batch 1 on 2 ranks (global batch 2)"), std::string::npos)
      << r.output;
  const fs::path variant = dir / "runs/ablate_pool/both";
  EXPECT_NE(teflow::ReadFileText((variant / "DONE").string()).find("ranks 2\n"), std::string::npos);
  for (const char* f : {"model.pt",
                        "checkpoint.pt",
                        "metrics.csv",
                        "eval.json",
                        "DONE",
                        "step_profile.json",
                        "best.pt"})
    EXPECT_TRUE(fs::exists(variant / f)) << f;
  std::ifstream csv(variant / "metrics.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + 4);  // one writer: the header and four steps, not eight
  // --resume on another number of ranks: accepted when train.batch_size keeps the global batch (2),
  // refused with both numbers otherwise.
  const std::map<std::string, double> two_ranks_eval = teflow::ReadMetricsJson(
      teflow::ReadFileText((variant / "eval.json").string()), "2-rank eval.json");
  // The validation during training was shared by the ranks too; on the smoke profile it scores the
  // eval frames, so best.pt's validation value is its evaluation's (and one process's, below).
  EXPECT_NE(r.output.find("validation after epoch 1 (step 4, 4 frames shared by 2 ranks)"),
            std::string::npos)
      << r.output;
  const std::string best = teflow::ReadFileText((variant / "best.json").string());
  const std::size_t at = best.find("\"value\": ");
  ASSERT_NE(at, std::string::npos) << best;
  EXPECT_NEAR(std::stod(best.substr(at + 9)), two_ranks_eval.at("bucketed_epe.dynamic.mean"), 1e-9)
      << best;
  fs::remove(variant / "DONE");
  const std::string one_process =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --resume --set runtime.output_dir=" + (dir / "runs").string() +
      " --set data.cache_dir=" + (dir / "cache").string();
  const Result other_batch = RunCommand(one_process);
  EXPECT_EQ(other_batch.code, 1) << other_batch.output;
  EXPECT_NE(other_batch.output.find(
                "was trained with 2 windows per step over all ranks; this run has 1 (1 rank(s) x "
                "train.batch_size 1): --resume needs the same global batch"),
            std::string::npos)
      << other_batch.output;
  const Result same_global = RunCommand(one_process + " --set train.batch_size=2");
  EXPECT_EQ(same_global.code, 0) << same_global.output;
  EXPECT_NE(same_global.output.find("train both: resumed from "), std::string::npos)
      << same_global.output;
  EXPECT_NE(same_global.output.find(" at step 4 "), std::string::npos) << same_global.output;
  EXPECT_TRUE(fs::exists(variant / "DONE"));
  // The 2 ranks evaluated rank 0's weights frame by frame between them; one process evaluating the
  // same weights (best.pt) gets the same numbers.
  const std::map<std::string, double> one_process_eval = teflow::ReadMetricsJson(
      teflow::ReadFileText((variant / "eval.json").string()), "1-process eval.json");
  ExpectSameMetrics(two_ranks_eval, one_process_eval, {1e-6, 0, false, ""});
  const Result bad = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --nproc 0");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--nproc 0: expected a number of ranks from 1 to 4096"),
            std::string::npos)
      << bad.output;
}

// train.sync_batch_norm: the plan and the log say so, and the 2 ranks train to the end (their
// synchronised batch norms meet in every forward and backward; the arithmetic is tested in
// tests/dist/test_distributed.cpp).
TEST(Cli, NprocTwoWithSyncBatchNormTrainsAndSaysSo) {
  const fs::path dir = TempDir("nproc_syncbn");
  const std::string command =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --set train.sync_batch_norm=true --set runtime.output_dir=" +
      (dir / "runs").string() + " --set data.cache_dir=" + (dir / "cache").string();
  const Result plan = RunCommand(command + " --dry-run");
  ASSERT_EQ(plan.code, 0) << plan.output;
  EXPECT_NE(plan.output.find(", batch norm synchronised over the ranks"), std::string::npos)
      << plan.output;
  const Result r = RunCommand(command + " --nproc 2");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("train both: batch norm synchronised over 2 ranks"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage train: both: 4 steps"), std::string::npos) << r.output;
  // One process: the option has no effect and the log does not claim it.
  const Result one = RunCommand(command + " --set runtime.output_dir=" + (dir / "one").string());
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_EQ(one.output.find("batch norm synchronised over"), std::string::npos) << one.output;
}

// A supervisor reading an extra output the backbone lacks (SemanticFlow's loss on DeFlow) stops
// the run before any data, labels or training, naming the output, the backbone and the variant.
TEST(Cli, ASupervisorNeedingAnExtraOutputTheBackboneLacksStopsTheRunAtOnce) {
  const fs::path dir = TempDir("extra_output_missing");
  const Result r = RunCommand(
      std::string(TEFLOW_RUN_BINARY) + " " + TEFLOW_SOURCE_DIR +
      "/experiments/compare_baselines.yaml --profile smoke --only semanticflow --replace "
      "'model={name: deflow}' --set runtime.output_dir=" +
      (dir / "out").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("variant semanticflow"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("extra output(s) 'instance_masks', which backbone/deflow does not "
                          "produce (it produces none)"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("stage labels"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "compare_baselines" / "semanticflow" / "config.yaml"));
}

// Solver variants on 2 ranks: each solves its share of the frames (7 of them, so the last round is
// partial), rank 0 scores them all: the numbers of one process.
TEST(Cli, NprocTwoSharesTheSolverFramesAndScoresThemAsOneProcess) {
  const fs::path dir = TempDir("nproc_solvers");
  const std::string command =
      std::string(TEFLOW_RUN_BINARY) + " " +
      (std::string(TEFLOW_SOURCE_DIR) + "/experiments/compare_baselines.yaml") +
      " --profile smoke --only ego_motion,icpflow --set data.cache_dir=" +
      (dir / "cache").string() + " --set runtime.output_dir=";
  const Result one = RunCommand(command + (dir / "one").string());
  ASSERT_EQ(one.code, 0) << one.output;
  const Result two = RunCommand(command + (dir / "two").string() + " --nproc 2");
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_NE(
      two.output.find(
          "stage eval: icpflow: solver/icpflow on 7 frame(s) of the val split, shared by 2 ranks"),
      std::string::npos)
      << two.output;
  for (const char* v : {"ego_motion", "icpflow"}) {
    const auto metrics = [&](const char* run) {
      const fs::path file = dir / run / "compare_baselines" / v / "eval.json";
      return teflow::ReadMetricsJson(teflow::ReadFileText(file.string()), file.string());
    };
    SCOPED_TRACE(v);
    ExpectSameMetrics(metrics("one"), metrics("two"), {});
  }
  EXPECT_NE(teflow::ReadFileText((dir / "two/compare_baselines/icpflow/eval.json").string())
                .find("\"ranks\": \"2\""),
            std::string::npos);
}

TEST(Cli, MainJobTrainsEvaluatesAndReports) {
  const fs::path dir = TempDir("main");
  const std::string command =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --set runtime.output_dir=" + (dir / "runs").string() +
      " --set data.cache_dir=" + (dir / "cache").string();
  const Result r = RunCommand(command);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("stage data: synth:smoke train: 2 scenes x 8 frames (2 generated)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage data: synth:smoke val: 1 scenes x 8 frames (1 generated)"),
            std::string::npos);
  EXPECT_NE(r.output.find("stage labels: 2 train scene(s), 2 labelled, 0 from cache"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage train: internal_only: 4 steps"), std::string::npos) << r.output;
  // Where the training time went, per part of the step (step_profile.json has the same parts).
  EXPECT_NE(r.output.find("internal_only: 4 steps, "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" s/step: window "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stage eval: both: 4 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| internal_only | "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Mean vs both (ours / paper)"), std::string::npos) << r.output;
  for (const char* v : {"internal_only", "external_only", "both"}) {
    for (const char* f : {"model.pt",
                          "checkpoint.pt",
                          "metrics.jsonl",
                          "metrics.csv",
                          "eval.json",
                          "eval.txt",
                          "DONE",
                          "validation.csv",
                          "best.pt",
                          "best.json",
                          "loss.png",
                          "step_profile.json"})
      EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool" / v / f)) << v << "/" << f;
    const std::string profile =
        teflow::ReadFileText((dir / "runs/ablate_pool" / v / "step_profile.json").string());
    EXPECT_EQ(profile.rfind("{\"steps\": 4, ", 0), 0u) << profile;
    for (const char* part : {"window",
                             "forward",
                             "supervision",
                             "backward",
                             "optimizer",
                             "logging",
                             "validation",
                             "checkpoint"})
      EXPECT_NE(profile.find("\"name\": \"" + std::string(part) + "\""), std::string::npos)
          << part << " in " << profile;
    // bev_auto 2 over the val scene (scene-2) sample frames 3..6: its first and last.
    EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool" / v / "bev/scene-2_3.png")) << v;
    EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool" / v / "bev/scene-2_6.png")) << v;
  }
  EXPECT_NE(r.output.find("stage eval: both: weights best.pt (step 4, epoch 1, the lowest "
                          "bucketed_epe.dynamic.mean "),
            std::string::npos)
      << r.output;
  for (const char* f : {"report.md", "report.csv", "report.json"})
    EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool" / f)) << f;
  // The end says where to look: the variants' pictures and the viewer for the last trained one.
  EXPECT_NE(r.output.find("/<variant>/ has loss.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" view --experiment " + Shipped() +
                          " --profile smoke --variant both "
                          "--pred both="),
            std::string::npos)
      << r.output;
  // --resume skips the finished variants and prints the same table from their eval.json.
  const Result again = RunCommand(command + " --resume");
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("stage train:"), std::string::npos) << again.output;
  const auto row = [](const std::string& text) {
    const std::size_t at = text.find("| both | ");
    return at == std::string::npos ? std::string() : text.substr(at, text.find('\n', at) - at);
  };
  EXPECT_FALSE(row(r.output).empty());
  EXPECT_EQ(row(again.output), row(r.output));
  // ... and which weights each finished variant scored, from its DONE.
  for (const std::string& text : {r.output, again.output})
    EXPECT_NE(text.find("* both: best.pt (step 4, epoch 1, the lowest "), std::string::npos)
        << text;
  EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool/internal_only/config.yaml"));
  EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool/both/config.yaml"));
  // `teflow label` on the same experiment reads the cached labels and draws them.
  const Result label =
      RunCommand(std::string(TEFLOW_TOOL_BINARY) + " label " + Shipped() +
                 " --profile smoke --set data.cache_dir=" + (dir / "cache").string() + " --viz " +
                 (dir / "viz").string());
  EXPECT_EQ(label.code, 0) << label.output;
  EXPECT_NE(label.output.find("labels (dufo, dufocluster): 0 scene(s) labelled, 2 from cache"),
            std::string::npos)
      << label.output;
  EXPECT_TRUE(fs::exists(dir / "viz/scene-0-frame4.png")) << label.output;
  // The targets stage ran before training: targets.json per variant and the report's second table.
  for (const char* v : {"internal_only", "external_only", "both"})
    EXPECT_TRUE(fs::exists(dir / "runs/ablate_pool" / v / "targets.json")) << v;
  EXPECT_NE(r.output.find("## Supervision targets and labels against the ground truth"),
            std::string::npos)
      << r.output;
  // `teflow supervise` with the trained model of a variant: its supervisor, backbone and labels
  // come from the experiment; the prediction is the checkpoint's (non-zero on static points).
  fs::path train_data;
  for (const auto& e : fs::recursive_directory_iterator(dir / "cache"))
    if (e.path().filename() == "scene-0.h5" && e.path().parent_path().filename() == "train")
      train_data = e.path().parent_path();
  ASSERT_FALSE(train_data.empty());
  const std::string supervise = std::string(TEFLOW_TOOL_BINARY) + " supervise --data " +
                                train_data.string() + " --scene scene-0 --frame 3 --experiment " +
                                Shipped() + " --profile smoke --variant both";
  const auto static_term = [](const std::string& text) {
    const std::size_t at = text.find("\nstatic_flow ");
    return at == std::string::npos ? -1.0 : std::stod(text.substr(at + 13));
  };
  const Result zero = RunCommand(supervise);
  ASSERT_EQ(zero.code, 0) << zero.output;
  EXPECT_NE(zero.output.find("variant both, profile smoke"), std::string::npos) << zero.output;
  EXPECT_NE(zero.output.find("prediction: zero"), std::string::npos) << zero.output;
  EXPECT_EQ(static_term(zero.output), 0.0) << zero.output;
  // The label stage's sidecars instead of labelling the scene again: the same window, the same
  // terms.
  fs::path sidecars;
  for (const auto& e : fs::directory_iterator(dir / "cache"))
    if (e.path().filename().string().rfind("labels-", 0) == 0) sidecars = e.path();
  ASSERT_FALSE(sidecars.empty());
  const Result cached = RunCommand(supervise + " --labels " + sidecars.string());
  ASSERT_EQ(cached.code, 0) << cached.output;
  EXPECT_NE(
      cached.output.find("labels: label sidecar " + (sidecars / "scene-0.h5").generic_string()),
      std::string::npos)
      << cached.output;
  EXPECT_NE(zero.output.find("labels: label chain"), std::string::npos) << zero.output;
  const auto after_labels = [](const std::string& text) {
    return text.substr(text.find("\nprediction: "));
  };
  EXPECT_EQ(after_labels(cached.output), after_labels(zero.output));
  const Result missing = RunCommand(supervise + " --labels " + (dir / "nowhere").string());
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("nowhere/scene-0.h5: no labels for scene scene-0"),
            std::string::npos)
      << missing.output;
  const Result trained =
      RunCommand(supervise + " --checkpoint " + (dir / "runs/ablate_pool/both/model.pt").string());
  ASSERT_EQ(trained.code, 0) << trained.output;
  EXPECT_NE(trained.output.find("prediction: backbone/deltaflow from"), std::string::npos)
      << trained.output;
  EXPECT_GT(static_term(trained.output), 0.0) << trained.output;
  // `teflow predict` on a variant's best.pt over the val split: the backbone comes from the file's
  // record, and `teflow eval` scores the written predictions to the run's own eval.json.
  fs::path val_data;
  for (const auto& e : fs::recursive_directory_iterator(dir / "cache"))
    if (e.path().filename() == "scene-2.h5" && e.path().parent_path().filename() == "val")
      val_data = e.path().parent_path();
  ASSERT_FALSE(val_data.empty());
  const std::string tool = TEFLOW_TOOL_BINARY;
  const Result predicted = RunCommand(
      tool + " predict --checkpoint " + (dir / "runs/ablate_pool/both/best.pt").string() +
      " --data " + val_data.string() + " --out " + (dir / "pred").string() + " --json " +
      (dir / "predict.json").string());
  ASSERT_EQ(predicted.code, 0) << predicted.output;
  EXPECT_NE(predicted.output.find("model   backbone/deltaflow (recorded in "), std::string::npos)
      << predicted.output;
  EXPECT_NE(predicted.output.find("frames  4 predicted (3 past frames each), 4 scored"),
            std::string::npos)
      << predicted.output;
  EXPECT_NE(predicted.output.find(" s per frame"), std::string::npos) << predicted.output;
  EXPECT_TRUE(fs::exists(dir / "pred/scene-2.h5"));
  EXPECT_TRUE(fs::exists(dir / "pred/index_eval.pkl"));
  const Result rescored =
      RunCommand(tool + " eval --data " + (dir / "pred").string() + " --pred prediction --json " +
                 (dir / "rescored.json").string());
  ASSERT_EQ(rescored.code, 0) << rescored.output;
  const auto run_values = teflow::ReadMetricsJson(
      teflow::ReadFileText((dir / "runs/ablate_pool/both/eval.json").string()), "eval.json");
  for (const fs::path& other : {dir / "predict.json",
                                dir / "rescored.json",
                                dir / "evaluated/ablate_pool/both/eval.json"}) {
    if (other.filename() == "eval.json") {
      // `teflow-run --evaluate-only --checkpoint`: the same file as variant `both` of a fresh
      // folder, no labels, no training; the folder of the trained run is refused, as is more than
      // one variant.
      const std::string evaluate =
          std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
          " --profile smoke --set data.cache_dir=" + (dir / "cache").string() +
          " --evaluate-only --checkpoint " + (dir / "runs/ablate_pool/both/best.pt").string();
      const Result evaluated = RunCommand(
          evaluate + " --only both --set runtime.output_dir=" + (dir / "evaluated").string());
      ASSERT_EQ(evaluated.code, 0) << evaluated.output;
      EXPECT_NE(evaluated.output.find("(--evaluate-only: no labels, no training)"),
                std::string::npos)
          << evaluated.output;
      EXPECT_EQ(evaluated.output.find("stage train:"), std::string::npos) << evaluated.output;
      EXPECT_NE(evaluated.output.find("| both | "), std::string::npos) << evaluated.output;
      EXPECT_TRUE(fs::exists(dir / "evaluated/ablate_pool/report.md"));
      const Result refused =
          RunCommand(evaluate + " --only both --set runtime.output_dir=" + (dir / "runs").string());
      EXPECT_EQ(refused.code, 1) << refused.output;
      EXPECT_NE(refused.output.find("holds a trained run of variant both; it is kept"),
                std::string::npos)
          << refused.output;
      const Result two =
          RunCommand(evaluate + " --only both,internal_only --set runtime.output_dir=" +
                     (dir / "two").string());
      EXPECT_EQ(two.code, 1) << two.output;
      EXPECT_NE(two.output.find(
                    "scores one model file as one variant; choose it with --only (variants: "),
                std::string::npos)
          << two.output;
    }
    const auto values =
        teflow::ReadMetricsJson(teflow::ReadFileText(other.string()), other.string());
    ExpectSameMetrics(run_values, values, {1e-12, 1e-5, true, " in " + other.string()});
  }
  // A model file that is not one, and data without a window: errors that name them.
  const Result not_model =
      RunCommand(tool + " predict --checkpoint " + (dir / "runs/ablate_pool/report.md").string() +
                 " --data " + val_data.string());
  EXPECT_EQ(not_model.code, 1) << not_model.output;
  EXPECT_NE(not_model.output.find("report.md: not a LibTorch model file"), std::string::npos)
      << not_model.output;
  const Result no_data = RunCommand(tool + " predict --checkpoint " +
                                    (dir / "runs/ablate_pool/both/best.pt").string() + " --data " +
                                    (dir / "nowhere").string());
  EXPECT_EQ(no_data.code, 1) << no_data.output;
  EXPECT_NE(no_data.output.find("--data " + (dir / "nowhere").string() + ": not a folder"),
            std::string::npos)
      << no_data.output;
  // `teflow supervise --checkpoint` without --backbone reads the record too.
  const Result recorded = RunCommand(tool + " supervise --data " + train_data.string() +
                                     " --scene scene-0 --frame 3 --checkpoint " +
                                     (dir / "runs/ablate_pool/both/model.pt").string());
  ASSERT_EQ(recorded.code, 0) << recorded.output;
  EXPECT_NE(recorded.output.find("prediction: backbone/deltaflow from"), std::string::npos)
      << recorded.output;
  // `teflow targets`: the same measurement without training; with ground-truth labels every label
  // accuracy and the purity are 100 %. (Last: the ground-truth chain adds a second label folder to
  // the cache, which the sidecar search above would see.)
  const std::string targets = std::string(TEFLOW_TOOL_BINARY) + " targets " + Shipped() +
                              " --profile smoke --set data.cache_dir=" + (dir / "cache").string() +
                              " --set runtime.output_dir=" + (dir / "targets").string();
  const Result measured = RunCommand(targets);
  ASSERT_EQ(measured.code, 0) << measured.output;
  EXPECT_NE(measured.output.find("Supervision targets and labels against the ground truth"),
            std::string::npos)
      << measured.output;
  for (const char* v : {"internal_only  ", "external_only  ", "both  "})
    EXPECT_NE(measured.output.find(v), std::string::npos) << v;
  EXPECT_TRUE(fs::exists(dir / "targets/ablate_pool/both/targets.json"));
  EXPECT_NE(measured.output.find("by class of the object a cluster mostly covers"),
            std::string::npos)
      << measured.output;
  const Result oracle =
      RunCommand(targets + " --variant both --set 'labels.chain=[{name: ground_truth}]'");
  ASSERT_EQ(oracle.code, 0) << oracle.output;
  const std::size_t both_at = oracle.output.find("\nboth  ");
  ASSERT_NE(both_at, std::string::npos) << oracle.output;
  const std::string line =
      oracle.output.substr(both_at, oracle.output.find('\n', both_at + 1) - both_at);
  int perfect = 0;
  for (std::size_t at = line.find("100.0 %"); at != std::string::npos;
       at = line.find("100.0 %", at + 1))
    ++perfect;
  EXPECT_EQ(perfect, 3) << oracle.output;  // static accuracy, dynamic accuracy, purity
  EXPECT_EQ(oracle.output.find("internal_only  "), std::string::npos) << oracle.output;
  fs::remove_all(dir);
}

// Honest selection (train.validation.split: select): best.pt is chosen on scenes of their own,
// generated after the val scenes, and the report says on which; without such scenes the run is
// refused before the labels stage, naming the keys.
TEST(Cli, BestCheckpointChosenOnASelectSplitApartFromTheScoredScenes) {
  const fs::path dir = TempDir("select");
  const std::string base =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --set runtime.output_dir=" + (dir / "runs").string() +
      " --set data.cache_dir=" + (dir / "cache").string() + " --set train.validation.split=select";
  const Result refused = RunCommand(base);
  EXPECT_NE(refused.code, 0) << refused.output;
  EXPECT_NE(refused.output.find("data.select_scenes >= 1"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("train.validation.split: val"), std::string::npos)
      << refused.output;
  // refused before the labels stage, not after minutes of labelling
  EXPECT_EQ(refused.output.find("stage labels:"), std::string::npos) << refused.output;
  EXPECT_EQ(refused.output.find("stage train: both: 4 steps"), std::string::npos) << refused.output;
  const Result r = RunCommand(base + " --set data.select_scenes=1");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("best.pt is chosen on the select split: synth:smoke select: 1 scenes"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(dir / "cache"));
  const std::string report = teflow::ReadFileText((dir / "runs/ablate_pool/report.md").string());
  EXPECT_NE(report.find("on the select split, scenes apart from those scored here"),
            std::string::npos)
      << report;
  // The default keeps choosing on the scored val scenes, and says so.
  const Result plain = RunCommand(
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --set runtime.output_dir=" + (dir / "runs-val").string() +
      " --set data.cache_dir=" + (dir / "cache").string());
  EXPECT_EQ(plain.code, 0) << plain.output;
  const std::string plain_report =
      teflow::ReadFileText((dir / "runs-val/ablate_pool/report.md").string());
  EXPECT_NE(plain_report.find("on the val split, the scenes scored here"), std::string::npos)
      << plain_report;
  fs::remove_all(dir);
}

TEST(Cli, TrainsAndEvaluatesOnAnOpenSceneFlowDatasetRoot) {
  // <root>/train and <root>/val as OpenSceneFlow keeps them, with the val folder's index_eval.pkl
  // naming the frames to evaluate; the shipped experiment runs on it through data.source alone.
  const fs::path dir = TempDir("osf_root"), root = dir / "av2";
  const std::string tool = TEFLOW_TOOL_BINARY;
  ASSERT_EQ(RunCommand(tool + " synth --preset smoke --scenes 2 --frames 8 --index --out " +
                       (root / "train").string())
                .code,
            0);
  ASSERT_EQ(RunCommand(tool + " synth --preset smoke --seed 5 --scenes 1 --frames 8 --out " +
                       (root / "val").string())
                .code,
            0);
  const std::string val_scene = "synth-smoke-5-0";
  const teflow::H5Scene scene((root / "val" / (val_scene + ".h5")).string());
  teflow::WriteIndexPkl((root / "val/index_eval.pkl").string(),
                        {{val_scene, scene.FrameKey(3)}, {val_scene, scene.FrameKey(5)}});
  const std::string run = std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
                          " --profile smoke --only both --set data.source=h5:" + root.string() +
                          " --set data.cache_dir=" + (dir / "cache").string();
  const Result r = RunCommand(run + " --set runtime.output_dir=" + (dir / "runs").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(
      r.output.find("stage data: h5:" + (root / "train").string() + " train: 2 scenes, 16 frames"),
      std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("h5:" + (root / "val").string() +
                          " val: 1 scenes, 8 frames, 2 eval frames (index_eval.pkl)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage labels: 2 train scene(s), 2 labelled"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage eval: both: the frames of " +
                          (root / "val/index_eval.pkl").string() + " (2)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stage eval: both: 2 frames"), std::string::npos) << r.output;
  // `teflow predict` over the same root scores the same two frames.
  const Result predicted =
      RunCommand(tool + " predict --checkpoint " +
                 (dir / "runs/ablate_pool/both/model.pt").string() + " --data h5:" + root.string());
  ASSERT_EQ(predicted.code, 0) << predicted.output;
  EXPECT_NE(predicted.output.find("frames  2 predicted (3 past frames each), 2 scored"),
            std::string::npos)
      << predicted.output;
  // A root without its val folder: the message names the root and what is missing.
  fs::rename(root / "val", dir / "val-elsewhere");
  const Result missing = RunCommand(run + " --set runtime.output_dir=" + (dir / "runs2").string());
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("data.source h5:" + root.string() +
                                ": an OpenSceneFlow dataset root (it has train/) without val/"),
            std::string::npos)
      << missing.output;
  fs::remove_all(dir);
}

// ablate_pool's `both` for 3 epochs of 8 smoke steps, a checkpoint every 5, cached under `dir`,
// written to dir/out.
std::string ThreeEpochSmoke(const fs::path& dir, const std::string& out) {
  return std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
         " --profile smoke --only both --set train.epochs=3" +
         " --set train.max_steps=0 --set train.checkpoint_every=5 --set data.cache_dir=" +
         (dir / "cache").string() + " --set runtime.output_dir=" + (dir / out).string();
}

TEST(Cli, ResumeAfterSigkillMidEpochEndsWithTheSameMetrics) {
  const fs::path dir = TempDir("resume");
  const auto command = [&](const std::string& out) { return ThreeEpochSmoke(dir, out); };
  const Result straight = RunCommand(command("a"));
  ASSERT_EQ(straight.code, 0) << straight.output;
  // 8 steps per epoch (2 scenes x 4 sample frames, batch 1), checkpoints at steps 5, 8, 10, 15, 16,
  // ...: killed at step 12, in the middle of epoch 2, two steps after the last checkpoint.
  const Result killed = RunCommand(command("b") + " --fault-kill-at-step 12");
  EXPECT_NE(killed.code, 0) << killed.output;
  const fs::path variant = dir / "b/ablate_pool/both";
  EXPECT_TRUE(fs::exists(variant / "checkpoint.pt"));
  EXPECT_FALSE(fs::exists(variant / "DONE"));
  // Resuming under a changed option is refused and leaves the checkpoint as it was.
  const Result changed = RunCommand(command("b") + " --resume --set train.lr=0.001");
  EXPECT_EQ(changed.code, 1) << changed.output;
  EXPECT_NE(changed.output.find("checkpoint.pt was written under another configuration (line "),
            std::string::npos)
      << changed.output;
  EXPECT_NE(changed.output.find("lr: 0.001' now, '  lr: 2.0e-3' in the checkpoint"),
            std::string::npos)
      << changed.output;
  const Result resumed = RunCommand(command("b") + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("at step 10 (epoch 2, 2 of 8 steps done)"), std::string::npos)
      << resumed.output;
  const auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const auto a = teflow::ReadMetricsJson(read(dir / "a/ablate_pool/both/eval.json"), "a");
  const auto b = teflow::ReadMetricsJson(read(variant / "eval.json"), "b");
  ExpectSameMetrics(a, b, {});
  // The log holds each of the 24 steps once, under one header.
  const std::string csv = read(variant / "metrics.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 25) << csv;
  const std::string straight_csv = read(dir / "a/ablate_pool/both/metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), straight_csv.substr(0, straight_csv.find('\n')));
  // One validation per epoch, the same values, and the same best checkpoint.
  const std::string validation = read(variant / "validation.csv");
  EXPECT_EQ(std::count(validation.begin(), validation.end(), '\n'), 4) << validation;
  EXPECT_EQ(validation, read(dir / "a/ablate_pool/both/validation.csv"));
  EXPECT_EQ(read(variant / "best.json"), read(dir / "a/ablate_pool/both/best.json"));
  fs::remove_all(dir);
}

// Nothing lost to a stop signal, a full disk or a broken cache file: SIGTERM during step 12 stops
// after it with checkpoint.pt written and --resume ends with the uninterrupted run's parameters,
// byte for byte; a disk that fills while the checkpoint is written fails the variant with the file
// named and no temporary left; a truncated scene and label sidecar in the cache are made again and
// the run's parameters are the clean run's.
TEST(Cli, SigtermFullDiskAndTruncatedCacheLoseNothing) {
  const fs::path dir = TempDir("faults");
  const auto command = [&](const std::string& out) { return ThreeEpochSmoke(dir, out); };
  const auto read = [](const fs::path& p) { return teflow::ReadFileText(p.string()); };
  const auto temporaries = [](const fs::path& root) {
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(root))
      n += e.path().extension() == ".tmp";
    return n;
  };
  const Result straight = RunCommand(command("a"));
  ASSERT_EQ(straight.code, 0) << straight.output;
  const std::string parameters = read(dir / "a/ablate_pool/both/model.pt");

  const Result stopped = RunCommand(command("b") + " --fault-signal-at-step 12");
  EXPECT_EQ(stopped.code, 128 + SIGTERM) << stopped.output;
  EXPECT_NE(stopped.output.find("train both: stopped by SIGTERM at step 12 of 24; "),
            std::string::npos)
      << stopped.output;
  EXPECT_NE(stopped.output.find("checkpoint.pt holds it: continue with --resume"),
            std::string::npos)
      << stopped.output;
  EXPECT_FALSE(fs::exists(dir / "b/ablate_pool/both/DONE"));
  const Result resumed = RunCommand(command("b") + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("at step 12 (epoch 2, 4 of 8 steps done)"), std::string::npos)
      << resumed.output;
  EXPECT_TRUE(read(dir / "b/ablate_pool/both/model.pt") == parameters);
  EXPECT_EQ(read(dir / "b/ablate_pool/both/validation.csv"),
            read(dir / "a/ablate_pool/both/validation.csv"));

  // Files of at most 100 KiB: the first checkpoint (~1.2 MB) fills the "disk".
  const Result full = RunCommand("trap '' XFSZ; ulimit -f 100; exec " + command("c"));
  EXPECT_EQ(full.code, 1) << full.output;
  EXPECT_NE(full.output.find("variant both failed: " + (dir / "c/ablate_pool/both").string() +
                             "/checkpoint.pt: not written: "),
            std::string::npos)
      << full.output;
  EXPECT_NE(full.output.find(" MiB free in "), std::string::npos) << full.output;
  EXPECT_EQ(full.output.find("terminate called"), std::string::npos) << full.output;
  EXPECT_EQ(temporaries(dir / "c"), 0);

  fs::path scene, sidecar;
  for (const auto& e : fs::recursive_directory_iterator(dir / "cache")) {
    if (e.path().filename() != "scene-0.h5") continue;
    (e.path().parent_path().filename() == "train" ? scene : sidecar) = e.path();
  }
  ASSERT_FALSE(scene.empty());
  ASSERT_FALSE(sidecar.empty());
  fs::resize_file(scene, fs::file_size(scene) / 3);
  fs::resize_file(sidecar, fs::file_size(sidecar) / 3);
  const Result again = RunCommand(command("d"));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("data: cached scene " + scene.string() +
                              ": cannot open the HDF5 file (truncated or corrupt?); generating "
                              "it again"),
            std::string::npos)
      << again.output;
  EXPECT_NE(again.output.find("labels: cached sidecar " + sidecar.string()), std::string::npos)
      << again.output;
  EXPECT_TRUE(read(dir / "d/ablate_pool/both/model.pt") == parameters);
  fs::remove_all(dir);
}

TEST(Cli, AVariantThatFailsIsReportedWithoutNumbersAndTheRunExitsOne) {
  if (torch::cuda::is_available()) GTEST_SKIP() << "needs a build without CUDA";
  const fs::path dir = TempDir("device");
  const Result r =
      RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --profile smoke --only both" +
                 " --set runtime.device=cuda --set runtime.output_dir=" + (dir / "runs").string() +
                 " --set data.cache_dir=" + (dir / "cache").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("runtime.device 'cuda' needs a CUDA build of LibTorch and a GPU"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("| both (failed) | – |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 variant(s) failed"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Cli, MisspelledPluginFailsWithTheAvailableOnesAndASuggestion) {
  const fs::path dir = TempDir("misspelled");
  const std::string file = Write(dir, "x.yaml", "supervisor:\n  name: flow_magnitud\n");
  const Result r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + file + " --dry-run");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(
      r.output.find(file + ":2:9: supervisor.name: no supervisor plugin named 'flow_magnitud' "
                           "(did you mean 'flow_magnitude'?)"),
      std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("available supervisor plugins: deflow, flow_magnitude"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(Cli, BadValuesFailWithFileLineColumnPathAndRule) {
  const fs::path dir = TempDir("bad");
  const std::string type = Write(dir, "type.yaml", "train:\n  epochs: three\n");
  Result r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + type + " --dry-run");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(type + ":2:11: train.epochs = 'three': expected an integer"),
            std::string::npos)
      << r.output;

  const std::string rule =
      Write(dir, "rule.yaml", "supervisor:\n  name: flow_magnitude\n  options:\n    norm: l3\n");
  r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + rule + " --dry-run");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(rule + ":4:11: supervisor.options.norm = 'l3': not an accepted value"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("accepted: l1, l2"), std::string::npos) << r.output;

  r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --dry-run --set train.lr=-1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("lr = -1. Violated constraint: lr > 0"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Cli, DryRunResolvesOptionsOfBuiltPlugins) {
  const fs::path dir = TempDir("built");
  const std::string file =
      Write(dir, "e.yaml", "supervisor:\n  name: flow_magnitude\n  options: {norm: l2}\n");
  const Result r = RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + file + " --dry-run");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("supervisor/flow_magnitude"), std::string::npos);
  EXPECT_NE(
      r.output.find(
          "options (resolved):\n        weight: 1.0\n        norm: l2\n        static_only: false"),
      std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(Cli, PluginsListsTheExamplePluginAndItsOptions) {
  Result r = RunCommand(std::string(TEFLOW_TOOL_BINARY) + " plugins");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("supervisor/flow_magnitude"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Residual-flow magnitude regularizer"), std::string::npos);
  EXPECT_NE(r.output.find("libteflow_supervisor_flow_magnitude.so"), std::string::npos);
  r = RunCommand(std::string(TEFLOW_TOOL_BINARY) + " plugins supervisor/flow_magnitude");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("norm"), std::string::npos);
  EXPECT_NE(r.output.find("one of: l1, l2"), std::string::npos) << r.output;
  r = RunCommand(std::string(TEFLOW_TOOL_BINARY) + " plugins supervisor/flow_magnitud");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("did you mean 'flow_magnitude'"), std::string::npos) << r.output;
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(RunCommand(TEFLOW_RUN_BINARY).code, 2);
  EXPECT_EQ(RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --no-such-flag").code,
            2);
  const Result only =
      RunCommand(std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --dry-run --only bothh");
  EXPECT_EQ(only.code, 1);
  EXPECT_NE(only.output.find("no variant 'bothh' (did you mean 'both'?)"), std::string::npos)
      << only.output;
}

}  // namespace

TEST(Cli, EvalScoresStoredPredictionsAndWritesJsonAndCsv) {
  const fs::path dir = TempDir("eval");
  const std::string tool = TEFLOW_TOOL_BINARY;
  const Result synth =
      RunCommand(tool + " synth --preset smoke --frames 4 --out " + (dir / "data").string());
  ASSERT_EQ(synth.code, 0) << synth.output;
  // The ground truth scored as a prediction: zero error, every value by its dotted name.
  const Result r =
      RunCommand(tool + " eval --data " + (dir / "data").string() + " --pred flow --json " +
                 (dir / "out.json").string() + " --csv " + (dir / "out.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("Three-way EPE (per_frame"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 frame(s) evaluated"), std::string::npos) << r.output;
  std::ifstream json_file(dir / "out.json");
  const std::string json((std::istreambuf_iterator<char>(json_file)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"threeway_epe.three_way\": 0,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"bucketed_epe.dynamic.mean\": 0,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"prediction\": \"flow\""), std::string::npos) << json;
  std::ifstream csv_file(dir / "out.csv");
  std::string header;
  std::getline(csv_file, header);
  EXPECT_EQ(header, "key,value");
  // A key that is not there: exit 1, the frame named, no JSON written.
  const Result missing = RunCommand(tool + " eval --data " + (dir / "data").string() +
                                    " --pred nsfp --json " + (dir / "missing.json").string());
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("no dataset 'nsfp' (the prediction key)"), std::string::npos)
      << missing.output;
  EXPECT_FALSE(fs::exists(dir / "missing.json"));
  fs::remove_all(dir);
}

TEST(Cli, StatsMeasuresAScenePrintsJsonAndRefusesToCompareMismatchedCrops) {
  const fs::path dir = TempDir("stats");
  const std::string tool = TEFLOW_TOOL_BINARY;
  const std::string cache = " --cache-dir " + (dir / "cache").string();
  const Result a = RunCommand(tool + " stats synth:smoke --scenes 1 --frames-per-scene 3" + cache +
                              " --frames --out " + (dir / "a.json").string());
  ASSERT_EQ(a.code, 0) << a.output;
  EXPECT_NE(a.output.find("ground share of all points"), std::string::npos) << a.output;
  EXPECT_NE(a.output.find("dynamic share of the non-ground points in the crop"), std::string::npos)
      << a.output;
  EXPECT_NE(a.output.find("scene-0 1600000000000000000"), std::string::npos)
      << a.output;  // --frames
  // The JSON file compares with itself: every ratio is 1.
  const Result same = RunCommand(tool + " stats " + (dir / "a.json").string() + " --compare " +
                                 (dir / "a.json").string());
  ASSERT_EQ(same.code, 0) << same.output;
  EXPECT_NE(same.output.find("A / B"), std::string::npos) << same.output;
  EXPECT_NE(same.output.find("1.00"), std::string::npos) << same.output;
  // Another crop: refused, naming both crops.
  const Result other = RunCommand(tool + " stats synth:smoke --scenes 1 --frames-per-scene 3" +
                                  cache + " --crop 20 --compare " + (dir / "a.json").string());
  EXPECT_EQ(other.code, 1) << other.output;
  EXPECT_NE(other.output.find("the crops differ"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("20 m"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("38.4 m"), std::string::npos) << other.output;
  const Result bad = RunCommand(tool + " stats nowhere");
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("synth:<preset>, h5:<folder>"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

namespace {

std::string ReadText(const fs::path& file) { return teflow::ReadFileText(file.string()); }

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Cli, SuperviseShowsEveryClusterPoolAndEachSwitchChangesIt) {
  const fs::path dir = TempDir("supervise");
  const std::string tool = TEFLOW_TOOL_BINARY;
  const Result synth =
      RunCommand(tool + " synth --preset cpu --frames 8 --out " + (dir / "data").string());
  ASSERT_EQ(synth.code, 0) << synth.output;
  const std::string base = tool + " supervise --data " + (dir / "data").string() +
                           " --scene synth-cpu-42069-0 --frame 4";
  // Paper defaults: the pool draws on t+1 and t−1 … t−3; the JSON has every cluster's candidates.
  const Result full = RunCommand(base + " --json " + (dir / "full.json").string());
  ASSERT_EQ(full.code, 0) << full.output;
  EXPECT_NE(full.output.find("labels: label chain dufomap + hdbscan"), std::string::npos)
      << full.output;
  EXPECT_NE(full.output.find("winner(source)"), std::string::npos) << full.output;
  const std::string json = ReadText(dir / "full.json");
  EXPECT_NE(json.find("\"supervisor\": \"teflow\""), std::string::npos);
  EXPECT_NE(json.find("\"window\": {\"points\": "), std::string::npos);
  const std::size_t clusters = Count(json, "\"cluster\": ");
  ASSERT_GT(clusters, 0u) << json;
  for (const char* source :
       {"\"source\": 1,", "\"source\": -1,", "\"source\": -3,", "\"source\": 0,"}) {
    EXPECT_GT(Count(json, source), 0u) << source;
  }
  // The released code's frames: no candidate from t−2 or t−3.
  const Result adjacent =
      RunCommand(base + " --set pool_frames=adjacent --json " + (dir / "adjacent.json").string());
  ASSERT_EQ(adjacent.code, 0) << adjacent.output;
  const std::string adj = ReadText(dir / "adjacent.json");
  EXPECT_EQ(Count(adj, "\"source\": -3,"), 0u);
  EXPECT_EQ(Count(adj, "\"source\": -2,"), 0u);
  EXPECT_GT(Count(adj, "\"source\": -1,"), 0u);
  // Internal only: one candidate per cluster, the (zero) prediction itself, and a zero cluster
  // loss.
  const Result internal = RunCommand(base + " --set candidate_pool=internal --json " +
                                     (dir / "internal.json").string());
  ASSERT_EQ(internal.code, 0) << internal.output;
  const std::string in = ReadText(dir / "internal.json");
  EXPECT_EQ(Count(in, "\"source\": "), Count(in, "\"cluster\": "));
  EXPECT_EQ(Count(in, "\"source\": 0,"), Count(in, "\"cluster\": "));
  EXPECT_NE(in.find("{\"name\": \"dynamic_cluster\", \"value\": 0,"), std::string::npos) << in;
  // SeFlow reports its one-candidate targets the same way.
  const Result seflow = RunCommand(base + " --supervisor seflow --set min_dynamic_points=10");
  ASSERT_EQ(seflow.code, 0) << seflow.output;
  EXPECT_NE(seflow.output.find("(t+1)"), std::string::npos) << seflow.output;
  // Bad input: a frame without t+1, an option out of range, a scene that is not there.
  const Result last = RunCommand(tool + " supervise --data " + (dir / "data").string() +
                                 " --scene synth-cpu-42069-0 --frame 7");
  EXPECT_EQ(last.code, 1);
  EXPECT_NE(last.output.find("--frame 7: "), std::string::npos) << last.output;
  EXPECT_NE(last.output.find("so t in 0..6"), std::string::npos) << last.output;
  const Result bad = RunCommand(base + " --set top_k=0");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.output.find("top_k"), std::string::npos) << bad.output;
  const Result nothing =
      RunCommand(tool + " supervise --data " + (dir / "data").string() + " --scene nope --frame 1");
  EXPECT_EQ(nothing.code, 1);
  EXPECT_NE(nothing.output.find("nope.h5 does not exist"), std::string::npos) << nothing.output;
  fs::remove_all(dir);
}

}  // namespace

namespace {

// What an OpenSceneFlow user does: scenes with index files, labels written into them, read back.
TEST(Cli, LabelIntoScenesWritesOpenSceneFlowsLabelsAndSynthNamesScenesTooShortToEvaluate) {
  const fs::path dir = TempDir("label_into");
  const std::string tool = TEFLOW_TOOL_BINARY;
  const std::string data = (dir / "train").string();
  const Result synth =
      RunCommand(tool + " synth --preset smoke --scenes 1 --frames 6 --index --out " + data);
  ASSERT_EQ(synth.code, 0) << synth.output;
  EXPECT_NE(
      synth.output.find(
          "warning: synth-smoke-42069-0: 6 frames, too short for index_eval (at least 21 frames"),
      std::string::npos)
      << synth.output;
  const std::string label = tool + " label " + Shipped() +
                            " --profile smoke --set data.cache_dir=" + (dir / "cache").string();
  const Result in_place = RunCommand(label + " --set data.source=h5:" + data + " --into-scenes");
  ASSERT_EQ(in_place.code, 0) << in_place.output;
  EXPECT_NE(in_place.output.find("labels written into 1 scene file(s), 6 frames, in " + data +
                                 ": dufo, dufocluster"),
            std::string::npos)
      << in_place.output;
  EXPECT_NE(in_place.output.find("OpenSceneFlow reads them with ssl_label: seflow_auto"),
            std::string::npos);
  EXPECT_NE(in_place.output.find("index files of " + data + " left as they are"), std::string::npos)
      << in_place.output;
  // The synthetic cache is never written into; copies of it are.
  const Result cache = RunCommand(label + " --into-scenes");
  EXPECT_EQ(cache.code, 1) << cache.output;
  EXPECT_NE(
      cache.output.find(
          "reads its scenes from teflow's cache, which must not change; use --into-copies DIR"),
      std::string::npos)
      << cache.output;
  const Result both =
      RunCommand(label + " --into-scenes --into-copies " + (dir / "copies").string());
  EXPECT_EQ(both.code, 2) << "the two are exclusive: " << both.output;
  // SeFlow++'s chain (compare_baselines' seflowpp row): dufo, cluster, nnd into the scene files,
  // which OpenSceneFlow reads with ssl_label=seflowpp_auto; the label itself stays in the sidecar.
  const std::string baselines =
      std::string(TEFLOW_SOURCE_DIR) + "/experiments/compare_baselines.yaml";
  const Result seflowpp = RunCommand(
      tool + " label " + baselines +
      " --profile smoke --variant seflowpp --set data.cache_dir=" + (dir / "cache").string() +
      " --set data.source=h5:" + data + " --into-copies " + (dir / "pp").string());
  ASSERT_EQ(seflowpp.code, 0) << seflowpp.output;
  EXPECT_NE(seflowpp.output.find("labels (dufo, cluster, nnd, seflowpp_auto): 1 scene(s) labelled"),
            std::string::npos)
      << seflowpp.output;
  EXPECT_NE(seflowpp.output.find("6 frames, in " + (dir / "pp").string() + ": dufo, cluster, nnd"),
            std::string::npos)
      << seflowpp.output;
  EXPECT_NE(seflowpp.output.find("OpenSceneFlow reads them with ssl_label: seflowpp_auto"),
            std::string::npos)
      << seflowpp.output;
  EXPECT_NE(
      seflowpp.output.find("kept in the sidecar only (not OpenSceneFlow labels): seflowpp_auto"),
      std::string::npos)
      << seflowpp.output;
  fs::remove_all(dir);
}

}  // namespace

namespace {

// Composing and swapping supervisors from the command line, as a loss author does.
TEST(Cli, SupervisorsAreSwappedAndAddedFromTheCommandLineWithHelpfulErrors) {
  const std::string run =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() + " --profile smoke --dry-run --only both";
  // --set of another name keeps TeFlow's options: the message says how to swap the section.
  Result r = RunCommand(run + " --set supervisor.name=smoothness");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown key 'candidate_pool'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(
                "(--set supervisor.name=smoothness renamed the plugin but kept the options of "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("use --replace 'supervisor={name: smoothness}')"), std::string::npos)
      << r.output;
  // --replace swaps it; --add-supervisor adds one; the row no longer carries the paper's numbers.
  r = RunCommand(run +
                 " --replace 'supervisor={name: smoothness, options: {k: 4}}' --add-supervisor "
                 "'{name: flow_magnitude, weight: 0.5}'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("supervisor/smoothness"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("supervisor/flow_magnitude"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("paper numbers not shown: the command line changed its supervisor"),
            std::string::npos)
      << r.output;
  // A constraint violated on the command line names the argument, not the file's line.
  r = RunCommand(run + " --set supervisor.options.top_k=0");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--set supervisor.options.top_k=0: supervisor.options.top_k = 0. "
                          "Violated constraint: top_k >= 1"),
            std::string::npos)
      << r.output;
  // An unknown plugin says where plugins are searched and how to add a folder.
  r = RunCommand(run + " --add-supervisor '{name: my_smooth}'");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no supervisor plugin named 'my_smooth'"), std::string::npos) << r.output;
  EXPECT_NE(
      r.output.find(
          "a plugin built elsewhere is found with --plugin-dir DIR or TEFLOW_PLUGIN_PATH=DIR"),
      std::string::npos)
      << r.output;
  r = RunCommand(run + " --plugin-dir /nonexistent/teflow-plugins");
  EXPECT_NE(r.output.find("plugin folder /nonexistent/teflow-plugins does not exist"),
            std::string::npos)
      << r.output;
  // `teflow plugins --plugin-dir` lists a folder's plugins.
  r = RunCommand(std::string(TEFLOW_TOOL_BINARY) + " plugins --plugin-dir " +
                 TEFLOW_TEST_PLUGIN_DIR + "/good");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("supervisor/test_good"), std::string::npos) << r.output;
}

// The composed objective trains and logs every term; the label stage is skipped when nothing
// reads labels.
TEST(Cli, AnAddedRegulariserTrainsBesideTeFlowAndIsLoggedAsItsOwnTerm) {
  const fs::path dir = TempDir("compose");
  const std::string common =
      std::string(TEFLOW_RUN_BINARY) + " " + Shipped() +
      " --profile smoke --only both --set runtime.output_dir=" + (dir / "runs").string() +
      " --set data.cache_dir=" + (dir / "cache").string();
  Result r = RunCommand(common + " --add-supervisor '{name: smoothness, weight: 0.1}'");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = ReadText(dir / "runs/ablate_pool/both/metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "epoch,step,lr,loss,teflow.chamfer,teflow.dynamic_chamfer,teflow.static_flow,teflow."
            "dynamic_cluster,"
            "smoothness.smoothness,seconds");
  EXPECT_NE(ReadText(dir / "runs/ablate_pool/report.md").find("Paper numbers not shown for both"),
            std::string::npos);
  r = RunCommand(common + " --replace 'supervisor={name: smoothness}' --set runtime.output_dir=" +
                 (dir / "alone").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("stage labels: both: skipped, its objective (smoothness) uses no labels"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

}  // namespace
