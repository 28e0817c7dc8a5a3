// segmenter/icp_poses: a scene whose stored poses are off by a known error is registered back to
// the true relative motion.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"

namespace {

std::shared_ptr<teflow::Segmenter> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Segmenter>("icp_poses",
                                                              teflow::ParseYaml(yaml, "test.yaml"));
}

TEST(IcpPoses, RecoversTheTrueRelativeMotionFromPerturbedPoses) {
  std::vector<teflow::Frame> frames =
      teflow::GenerateSynthScene(teflow::SynthPresetNamed("cpu"), 42069, 0, 4);
  std::vector<torch::Tensor> truth;
  for (auto& f : frames) truth.push_back(f.pose.clone());
  // Perturb frames 1..3: 0.2 m forward, 0.1 m up and 0.5 deg of yaw per frame, accumulating
  // (drift).
  for (std::size_t i = 1; i < frames.size(); ++i) {
    torch::Tensor error = torch::eye(4, torch::kFloat64);
    const double yaw = 0.5 * M_PI / 180.0 * static_cast<double>(i);
    error[0][0] = std::cos(yaw), error[0][1] = -std::sin(yaw), error[1][0] = std::sin(yaw),
    error[1][1] = std::cos(yaw);
    error[0][3] = 0.2 * static_cast<double>(i);
    error[2][3] = 0.1 * static_cast<double>(i);
    frames[i].pose = frames[i].pose.matmul(error);
  }
  teflow::InMemoryScene scene("drift", frames);
  teflow::SceneLabels labels(4);
  Make("{}")->Label(scene, labels, {});
  // Frame-to-frame motion within 3 cm (the scene's moving cars and range noise pull on the fit);
  // relative to frame 0 the drift shrinks from 0.2-0.6 m to a few centimetres.
  auto error = [](const torch::Tensor& a, const torch::Tensor& b) {
    return (a - b).abs().max().item<double>();
  };
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const auto k = static_cast<int64_t>(i);
    const double step =
        error(teflow::RelativePose(labels.At(k, "pose_refined"), labels.At(k - 1, "pose_refined")),
              teflow::RelativePose(truth[i], truth[i - 1]));
    const double drift =
        error(teflow::RelativePose(labels.At(k, "pose_refined"), labels.At(0, "pose_refined")),
              teflow::RelativePose(truth[i], truth[0]));
    const double given = error(teflow::RelativePose(frames[i].pose, frames[0].pose),
                               teflow::RelativePose(truth[i], truth[0]));
    EXPECT_LT(step, 0.03) << "frame " << i;
    EXPECT_LT(drift, given / 3) << "frame " << i;
    EXPECT_GT(given, 0.15) << "frame " << i;
  }
  EXPECT_THROW(Make("{voxel: 0}"), teflow::ConfigError);
}

}  // namespace
