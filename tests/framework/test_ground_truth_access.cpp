// Who may see the ground truth: a supervisor asking for it must be registered as an oracle
// (CreateSupervisor refuses any other with a clear error), and the label stage hands a segmenter
// that is not an oracle the scene without its ground-truth fields.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/segmenter.hpp"
#include "teflow/api/supervisor.hpp"
#include "teflow/core/error.hpp"
#include "teflow/run/label_stage.hpp"

namespace teflow {
namespace {

struct NoOptions {
  template <class V>
  void Visit(V&) {}
  void Validate(OptionsCheck&) const {}
};

// Asks for the ground truth; registered below once as an oracle and once not.
class GroundTruthReader final : public Supervisor {
 public:
  using Options = NoOptions;
  explicit GroundTruthReader(const Options&) {}
  SupervisorNeeds Needs() const override {
    SupervisorNeeds needs;
    needs.ground_truth = true;
    return needs;
  }
  std::vector<LossTerm> Compute(const Batch&, const std::vector<torch::Tensor>&) override {
    return {};
  }
};

TEST(GroundTruthAccess, ASupervisorAskingForGroundTruthMustBeAnOracle) {
  Registry registry;
  registry.Register<Supervisor, GroundTruthReader>("peeking_loss",
                                                   "asks for the ground truth, not an oracle");
  registry.Register<Supervisor, GroundTruthReader>("supervised_loss", "an oracle", /*oracle=*/true);
  try {
    CreateSupervisor(registry, "peeking_loss", ConfigNode::Map(), "exp.yaml:3:9: supervisor.name");
    FAIL() << "a non-oracle supervisor was given the ground truth";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(
        m.find("exp.yaml:3:9: supervisor.name: supervisor/peeking_loss asks for the ground truth"),
        std::string::npos)
        << m;
    EXPECT_NE(m.find("TEFLOW_ORACLE_PLUGIN"), std::string::npos) << m;
  }
  EXPECT_TRUE(
      CreateSupervisor(registry, "supervised_loss", ConfigNode::Map())->Needs().ground_truth);
  EXPECT_TRUE(registry.Find("supervisor", "supervised_loss").info.oracle);
  EXPECT_FALSE(registry.Find("supervisor", "peeking_loss").info.oracle);
}

// Records whether the frames it was given carry flow and instances.
class FlowSpy final : public Segmenter {
 public:
  using Options = NoOptions;
  explicit FlowSpy(const Options&) {}
  std::vector<std::string> Consumes() const override { return {}; }
  std::vector<std::string> Produces() const override { return {"dufo"}; }
  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext&) override {
    for (int64_t i = 0; i < scene.size(); ++i) {
      const Frame f = scene.Read(i);
      const bool sees = f.flow.defined() || f.instance_id.defined() || f.flow_category.defined();
      labels.frames[static_cast<std::size_t>(i)]["dufo"] =
          torch::full({f.size()}, sees ? 1 : 0, torch::kUInt8);
    }
  }
};

TEST(GroundTruthAccess, TheLabelStageGivesOnlyOracleSegmentersTheGroundTruth) {
  Registry::Global().Register<Segmenter, FlowSpy>("flow_spy_plain", "test segmenter");
  Registry::Global().Register<Segmenter, FlowSpy>(
      "flow_spy_oracle", "test segmenter", /*oracle=*/true);
  Frame f;
  f.points = torch::zeros({3, 3});
  f.pose = torch::eye(4, torch::kFloat64);
  f.flow = torch::zeros({3, 3});
  f.instance_id = torch::ones({3}, torch::kInt16);
  f.flow_category = torch::ones({3}, torch::kUInt8);
  const InMemoryScene scene("s", {f, f});
  EXPECT_EQ(LabelScene(scene, {PluginRef().name("flow_spy_plain")}, 1)
                .At(0, "dufo")
                .sum()
                .item<int64_t>(),
            0);
  EXPECT_EQ(LabelScene(scene, {PluginRef().name("flow_spy_oracle")}, 1)
                .At(0, "dufo")
                .sum()
                .item<int64_t>(),
            3);
}

}  // namespace
}  // namespace teflow
