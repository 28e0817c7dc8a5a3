// The extra-outputs channel (teflow/api/extra_outputs.hpp): a tiny backbone with a per-point
// "score" beside its flow and a supervisor that trains the score alone. Checks that the trainer
// hands the extras to the supervisor (the score head learns its target, the flow head gets no
// gradient), that the composed objective passes them to its parts and merges the names, that
// training refuses a backbone lacking a needed output before any step, and ExtraOutput's errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../framework/test_helpers.hpp"
#include "teflow/api/window_needs.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/train/objective.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// flow = Linear(3 → 3)(0.01 p); score = σ(Linear(3 → 1)(0.01 p)) [N, 1] (the extra output).
class ScoringBackbone final : public Backbone {
 public:
  ScoringBackbone() {
    flow_ = register_module("flow", torch::nn::Linear(3, 3));
    score_ = register_module("score", torch::nn::Linear(3, 1));
  }
  BackboneNeeds Needs() const override { return BackboneNeeds::ForFrames(2); }
  std::vector<std::string> ExtraOutputNames() const override { return {"score"}; }
  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    return ForwardWithExtras(batch).flow;
  }
  BackboneOutputs ForwardWithExtras(const Batch& batch) override {
    BackboneOutputs out;
    for (const Window& w : batch.windows) {
      out.flow.push_back(flow_(w.points * 0.01));
      out.extras["score"].push_back(torch::sigmoid(score_(w.points * 0.01)));
    }
    return out;
  }
  torch::nn::Linear flow_{nullptr}, score_{nullptr};
};

// A flow-only backbone: no extra outputs.
class FlowOnlyBackbone final : public Backbone {
 public:
  FlowOnlyBackbone() { flow_ = register_module("flow", torch::nn::Linear(3, 3)); }
  BackboneNeeds Needs() const override { return BackboneNeeds::ForFrames(2); }
  std::vector<torch::Tensor> Forward(const Batch& batch) override {
    std::vector<torch::Tensor> flow;
    for (const Window& w : batch.windows) flow.push_back(flow_(w.points * 0.01));
    return flow;
  }
  torch::nn::Linear flow_{nullptr};
};

// One term: mean (score − 0.8)² over the points, from the extra output "score".
class ScoreSupervisor final : public Supervisor {
 public:
  SupervisorNeeds Needs() const override {
    SupervisorNeeds needs;
    needs.frames = {+1};
    needs.extra_outputs = {"score"};
    return needs;
  }
  std::vector<LossTerm> Compute(const Batch&, const std::vector<torch::Tensor>&) override {
    throw ConfigError("score supervisor: needs the extra output 'score'");
  }
  std::vector<LossTerm> ComputeWithExtras(const Batch& batch,
                                          const std::vector<torch::Tensor>&,
                                          const ExtraOutputs& extras) override {
    const auto& score = ExtraOutput(extras, "score", batch, "supervisor/score");
    return {{"score", (torch::cat(score) - 0.8).pow(2).mean(), 1.0}};
  }
};

Batch SmokeBatch() {
  const InMemoryScene scene("s", GenerateSynthScene(SynthPresetNamed("smoke"), 3, 0, 3));
  Batch batch;
  batch.windows.push_back(BuildWindow(scene, 0, WindowsFor(BackboneNeeds::ForFrames(2), {})));
  return batch;
}

TEST(ExtraOutputs, TheTrainerHandsThemToTheSupervisorAndOnlyTheirHeadLearns) {
  const InMemoryScene scene("s", GenerateSynthScene(SynthPresetNamed("smoke"), 3, 0, 4));
  torch::manual_seed(2);
  ScoringBackbone backbone;
  ScoreSupervisor supervisor;
  const torch::Tensor flow_before = backbone.flow_->weight.detach().clone();
  const Batch batch = SmokeBatch();
  const double before =
      supervisor.ComputeWithExtras(batch, {}, backbone.ForwardWithExtras(batch).extras)[0]
          .value.item<double>();
  const fs::path dir = test::TempDir("extra_outputs_train");
  TrainJob job;
  job.label = "score";
  job.scenes = {&scene};
  job.window = WindowsFor(backbone.Needs(), supervisor.Needs());
  job.train.epochs(20).batch_size(1).lr(5e-2).seed(7);
  job.train.validation().every(0);
  job.output_dir = dir.string();
  Train(backbone, supervisor, job);
  const double after =
      supervisor.ComputeWithExtras(batch, {}, backbone.ForwardWithExtras(batch).extras)[0]
          .value.item<double>();
  EXPECT_LT(after, 0.2 * before) << "before " << before << ", after " << after;
  EXPECT_TRUE(backbone.flow_->weight.equal(flow_before)) << "the flow head has no gradient";
  fs::remove_all(dir);
}

TEST(ExtraOutputs, TrainingRefusesABackboneWithoutTheOutputBeforeAnyStep) {
  const InMemoryScene scene("s", GenerateSynthScene(SynthPresetNamed("smoke"), 3, 0, 3));
  FlowOnlyBackbone backbone;
  ScoreSupervisor supervisor;
  TrainJob job;
  job.scenes = {&scene};
  job.model.name = "flow_only";
  job.window = WindowsFor(backbone.Needs(), supervisor.Needs());
  job.output_dir = test::TempDir("extra_outputs_refused").string();
  const std::string message = test::ErrorOf<ConfigError>([&] { Train(backbone, supervisor, job); });
  EXPECT_NE(message.find("'score'"), std::string::npos) << message;
  EXPECT_NE(message.find("backbone/flow_only"), std::string::npos) << message;
  EXPECT_NE(message.find("produces none"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(fs::path(job.output_dir) / "metrics.csv"));
  ScoringBackbone scoring;
  EXPECT_NO_THROW(RequireExtraOutputs(scoring, "backbone/scoring", supervisor.Needs()));
  fs::remove_all(job.output_dir);
}

TEST(ExtraOutputs, TheComposedObjectivePassesThemToItsPartsAndMergesTheNames) {
  auto objective =
      ComposeSupervisors({std::make_shared<ScoreSupervisor>(), std::make_shared<ScoreSupervisor>()},
                         {"a", "b"},
                         {1.0, 2.0});
  EXPECT_EQ(objective->Needs().extra_outputs, std::vector<std::string>{"score"});
  torch::manual_seed(1);
  ScoringBackbone backbone;
  const Batch batch = SmokeBatch();
  const BackboneOutputs out = backbone.ForwardWithExtras(batch);
  const auto terms = objective->ComputeWithExtras(batch, out.flow, out.extras);
  ASSERT_EQ(terms.size(), 2u);
  const double expected = (out.extras.at("score")[0] - 0.8).pow(2).mean().item<double>();
  EXPECT_NEAR(terms[0].value.item<double>(), expected, 1e-7);
  EXPECT_EQ(terms[1].name, "b.score");
  EXPECT_DOUBLE_EQ(terms[1].weight, 2.0);
  EXPECT_EQ(objective->InspectWithExtras(batch, out.flow, out.extras).terms.size(), 2u);
  EXPECT_THROW(objective->Compute(batch, out.flow), ShapeError);  // no extras: the part refuses
}

TEST(ExtraOutputs, ExtraOutputNamesWhatIsMissingOrMisshapen) {
  const Batch batch = SmokeBatch();
  const int64_t n = batch.windows[0].points.size(0);
  ExtraOutputs extras;
  extras["masks"] = {torch::zeros({n, 4})};
  EXPECT_EQ(ExtraOutput(extras, "masks", batch, "p").front().size(1), 4);
  std::string m = test::ErrorOf<ShapeError>([&] { ExtraOutput(extras, "score", batch, "p"); });
  EXPECT_NE(m.find("no extra output 'score' (it gave masks)"), std::string::npos) << m;
  extras["masks"] = {torch::zeros({n + 1, 4})};
  m = test::ErrorOf<ShapeError>([&] { ExtraOutput(extras, "masks", batch, "p"); });
  EXPECT_NE(m.find("one row per point"), std::string::npos) << m;
  extras["masks"] = {};
  m = test::ErrorOf<ShapeError>([&] { ExtraOutput(extras, "masks", batch, "p"); });
  EXPECT_NE(m.find("0 tensors for 1 windows"), std::string::npos) << m;
}

}  // namespace
}  // namespace teflow
