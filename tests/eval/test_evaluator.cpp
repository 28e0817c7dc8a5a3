// The evaluator: the MetricFrame of one frame (mask, pose flow) by hand, the report formats, and
// whole synthetic scenes scored from stored predictions — perfect (0 everywhere) and ego motion
// only (the field's "Ego Motion Flow" row: dynamic normalised EPE 1 for every moving class).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>

#include "../framework/test_helpers.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/eval/evaluator.hpp"
#include "teflow/eval/stored_predictions.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/tool_defaults.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;
using test::ErrorOf;

torch::Tensor Translation(double x, double y) {
  torch::Tensor pose = torch::eye(4, torch::kFloat64);
  pose[0][3] = x;
  pose[1][3] = y;
  return pose;
}

Frame FourPoints() {
  Frame f;
  f.scene = "s";
  f.key = "100";
  f.points = torch::tensor({{1.f, 0.f, 0.f}, {2.f, 0.f, 0.f}, {3.f, 0.f, 0.f}, {4.f, 0.f, 0.f}});
  f.pose = Translation(10, 0);
  f.flow = torch::tensor({{-1.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {-1.f, 0.f, 0.f}, {-1.f, 0.f, 0.f}});
  f.eval_mask = torch::tensor({true, true, false, true}).reshape({4, 1});  // stored (N, 1)
  f.ground_mask = torch::tensor({false, false, false, true});
  return f;
}

TEST(Evaluator, MetricFrameKeepsEvalMaskAndNotGroundWithPoseFlow) {
  // The ego moves +1 m in x: static points move -1 m in its frame (pose_{t+1}^-1 · pose_t).
  std::vector<std::string> notes;
  const Frame f = FourPoints();
  const MetricFrame m = MakeMetricFrame(f, Translation(11, 0), f.flow + 0.5, &notes);
  ASSERT_EQ(m.points.size(0), 2);  // point 2 is outside the eval mask, point 3 is ground
  EXPECT_TRUE(torch::allclose(m.points, torch::tensor({{1.f, 0.f, 0.f}, {2.f, 0.f, 0.f}})));
  EXPECT_TRUE(torch::allclose(m.pose_flow, torch::tensor({{-1.f, 0.f, 0.f}, {-1.f, 0.f, 0.f}})));
  EXPECT_TRUE(torch::allclose(m.prediction, m.gt_flow + 0.5));
  EXPECT_TRUE(m.valid.all().item<bool>());
  EXPECT_EQ(m.category.sum().item<int64_t>(), 0);
  EXPECT_EQ(notes.size(), 2u) << "notes name the missing flow_is_valid and categories";
  // Without eval mask and ground mask every point is evaluated.
  Frame bare = FourPoints();
  bare.eval_mask = torch::Tensor();
  bare.ground_mask = torch::Tensor();
  EXPECT_EQ(MakeMetricFrame(bare, Translation(11, 0), bare.flow).points.size(0), 4);
  // Bad input names the frame and tensor.
  EXPECT_NE(ErrorOf<DataError>([&] {
              MakeMetricFrame(f, Translation(11, 0), torch::zeros({3, 3}));
            }).find("scene s, frame 100: the prediction has shape [3, 3], expected [4, 3]"),
            std::string::npos);
  Frame no_gt = FourPoints();
  no_gt.flow = torch::Tensor();
  EXPECT_NE(ErrorOf<DataError>([&] {
              MakeMetricFrame(no_gt, Translation(11, 0), f.flow);
            }).find("no ground-truth flow"),
            std::string::npos);
}

TEST(Evaluator, ReportFormats) {
  EvalReport r;
  r.frames = 3;
  r.values = {{"a.x", 0.1}, {"a.y", std::nan("")}, {"b.z", 2.0}};
  r.tables = {{"a", "table a\n"}};
  r.notes = {"say \"hi\""};
  r.context = {{"data", "folder"}};
  EXPECT_EQ(r.ToCsv(), "key,value\na.x,0.1\na.y,nan\nb.z,2\n");
  const std::string json = r.ToJson();
  EXPECT_NE(json.find("\"a.x\": 0.1,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"a.y\": null,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"frames\": 3"), std::string::npos) << json;
  EXPECT_NE(json.find("\"data\": \"folder\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"say \\\"hi\\\"\""), std::string::npos) << json;
  EXPECT_NE(r.ToText().find("table a\n3 frame(s) evaluated\nnote: say"), std::string::npos)
      << r.ToText();
  EXPECT_DOUBLE_EQ(r.Value("b.z"), 2.0);
  EXPECT_TRUE(std::isnan(r.Value("missing")));
  EXPECT_EQ(ParseMetricList("threeway_epe, bucketed_epe").size(), 2u);
  EXPECT_THROW(ParseMetricList("threeway_epe,"), ConfigError);
}

class StoredPredictions : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    LoadSessionPlugins({});
    dir_ = fs::temp_directory_path() / ("teflow_test_eval_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    const std::vector<Frame> frames = GenerateSynthScene(SynthPresetNamed("smoke"), 42069, 0, 6);
    const std::string file = (dir_ / (frames.front().scene + ".h5")).string();
    WriteH5Scene(file, frames);
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
      const Frame& f = frames[i];
      const torch::Tensor pose_flow =
          TransformPoints(f.points, RelativePose(f.pose, frames[i + 1].pose)) - f.points;
      WriteH5Prediction(file, f.key, "ego_motion_only", pose_flow);
    }
    scene_ = frames.front().scene;
    keys_.clear();
    for (const Frame& f : frames) keys_.push_back(f.key);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static EvalReport Score(const std::string& pred, const std::string& index = "") {
    StoredEvalRequest request;
    request.folder = dir_.string();
    request.prediction = pred;
    request.metrics = LoadToolDefaults().metrics;
    request.index = index;
    return EvaluateStoredPredictions(request);
  }

  static fs::path dir_;
  static std::string scene_;
  static std::vector<std::string> keys_;
};
fs::path StoredPredictions::dir_;
std::string StoredPredictions::scene_;
std::vector<std::string> StoredPredictions::keys_;

TEST_F(StoredPredictions, PerfectPredictionScoresZeroEverywhere) {
  const EvalReport r = Score("flow");
  EXPECT_EQ(r.frames, 5);  // every frame with a next frame
  for (const MetricValue& v : r.values) {
    if (v.key.find("frames") != std::string::npos || v.key.find("accuracy") != std::string::npos ||
        v.key.find(".points.") != std::string::npos) {
      continue;  // counts, not errors
    }
    if (v.key == "threeway_epe.iou") {
      EXPECT_NEAR(v.value, 1.0, 1e-5);
    } else if (!std::isnan(v.value)) {
      EXPECT_EQ(v.value, 0.0) << v.key;
    }
  }
  EXPECT_EQ(r.Value("threeway_epe.accuracy_strict"), 1.0);
  // Background never has a dynamic column (NaN -> null in JSON).
  EXPECT_TRUE(std::isnan(r.Value("bucketed_epe.dynamic.background")));
  EXPECT_NE(r.ToJson().find("\"bucketed_epe.dynamic.background\": null"), std::string::npos);
}

TEST_F(StoredPredictions, EgoMotionOnlyGivesDynamicNormalisedErrorOne) {
  const EvalReport r = Score("ego_motion_only");
  int moving_classes = 0;
  for (const char* c : {"car", "other_vehicles", "pedestrian", "wheeled_vru"}) {
    const double d = r.Value(std::string("bucketed_epe.dynamic.") + c);
    if (std::isnan(d)) continue;  // no moving point of that class in these frames
    ++moving_classes;
    EXPECT_NEAR(d, 1.0, 1e-5) << c;
  }
  EXPECT_GE(moving_classes, 2);
  EXPECT_NEAR(r.Value("bucketed_epe.dynamic.mean"), 1.0, 1e-5);
  EXPECT_NEAR(r.Value("bucketed_epe.static.background"),
              0.0,
              1e-5);  // background is static: pose flow is right
  EXPECT_GT(r.Value("threeway_epe.epe_fd"), 0.1);
  EXPECT_EQ(r.Value("threeway_epe.iou"), 0.0);  // nothing is predicted dynamic
}

TEST_F(StoredPredictions, IndexFilesAndErrorsNameTheProblem) {
  const std::string index = (dir_ / "two.pkl").string();
  WriteIndexPkl(index, {{scene_, keys_[1]}, {scene_, keys_[5]}});  // keys_[5] is the last frame
  const EvalReport r = Score("flow", index);
  EXPECT_EQ(r.frames, 1);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("1 index entry is the last frame of a scene"), std::string::npos);
  EXPECT_NE(
      ErrorOf<DataError>([] { Score("ego_motoin_only"); }).find("did you mean 'ego_motion_only'"),
      std::string::npos);
  WriteIndexPkl(index, {{"no_such_scene", keys_[1]}});
  EXPECT_NE(ErrorOf<DataError>([&] { Score("flow", index); }).find("names scene 'no_such_scene'"),
            std::string::npos);
  WriteIndexPkl(index, {{scene_, "123"}});
  EXPECT_NE(ErrorOf<DataError>([&] { Score("flow", index); }).find("has no frame group '123'"),
            std::string::npos);
  EXPECT_NE(ErrorOf<PluginNotFoundError>([] {
              StoredEvalRequest request;
              request.folder = dir_.string();
              request.prediction = "flow";
              request.metrics = ParseMetricList("threeway");
              EvaluateStoredPredictions(request);
            }).find("did you mean 'threeway_epe'"),
            std::string::npos);
  EXPECT_NE(ErrorOf<DataError>([] {
              StoredEvalRequest request;
              request.folder = (dir_ / "missing").string();
              request.prediction = "flow";
              EvaluateStoredPredictions(request);
            }).find("not a folder of .h5 scene files"),
            std::string::npos);
}

}  // namespace
}  // namespace teflow
