// The composed objective (train/objective.hpp): terms prefixed and weighted, the total and its
// gradient equal to the weighted sum of the parts', needs merged, one part unchanged, and the
// errors for a bad weight or a supervisor named twice.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "../framework/test_helpers.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/train/objective.hpp"

namespace teflow {
namespace {

struct ScaleOptions {
  TEFLOW_ARG(double, scale) = 1.0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, scale, "multiplier");
  }
  void Validate(OptionsCheck&) const {}
};

// Two terms: scale · mean |f|² (weight 1) and sum f_x (weight 0.5); needs frame +1 and dynamic
// labels.
class SquareLoss final : public Supervisor {
 public:
  using Options = ScaleOptions;
  explicit SquareLoss(const Options& o) : scale_(o.scale()) {}
  SupervisorNeeds Needs() const override {
    SupervisorNeeds n;
    n.frames = {+1};
    n.dynamic_labels = true;
    return n;
  }
  std::vector<LossTerm> Compute(const Batch&, const std::vector<torch::Tensor>& flow) override {
    return {{"square", scale_ * flow[0].pow(2).sum(1).mean(), 1.0},
            {"sum_x", flow[0].select(1, 0).sum(), 0.5}};
  }

 private:
  double scale_;
};

// One term: mean |f_i − f_{i+1}| over consecutive rows; needs frames −1 and +1, no labels.
class NeighbourLoss final : public Supervisor {
 public:
  using Options = ScaleOptions;
  explicit NeighbourLoss(const Options&) {}
  SupervisorNeeds Needs() const override {
    SupervisorNeeds n;
    n.frames = {+1, -1};
    return n;
  }
  std::vector<LossTerm> Compute(const Batch&, const std::vector<torch::Tensor>& flow) override {
    const torch::Tensor f = flow[0];
    return {{"smooth", (f.slice(0, 1) - f.slice(0, 0, -1)).norm(2, 1).mean(), 1.0}};
  }
};

Registry& TestRegistry() {
  static Registry* registry = [] {
    auto* r = new Registry;
    r->Register<Supervisor, SquareLoss>("square_loss", "test");
    r->Register<Supervisor, NeighbourLoss>("neighbour_loss", "test");
    return r;
  }();
  return *registry;
}

ConfigNode Options(const std::string& yaml) { return ParseYaml(yaml, "test.yaml"); }

TEST(Objective, TermsArePrefixedAndWeightedAndTheTotalIsTheWeightedSumOfTheParts) {
  const std::vector<ObjectivePart> parts = {{"square_loss", Options("{scale: 2}"), 1.0, "a"},
                                            {"neighbour_loss", Options("{}"), 0.25, "b"}};
  auto objective = CreateObjective(TestRegistry(), parts);
  Batch batch;
  batch.windows.resize(1);
  const torch::Tensor flow =
      torch::tensor({{1.0f, 2.0f, 0.0f}, {0.0f, 0.0f, 2.0f}, {3.0f, 0.0f, 0.0f}})
          .requires_grad_(true);
  const std::vector<LossTerm> terms = objective->Compute(batch, {flow});
  ASSERT_EQ(terms.size(), 3u);
  EXPECT_EQ(terms[0].name, "square_loss.square");
  EXPECT_EQ(terms[1].name, "square_loss.sum_x");
  EXPECT_EQ(terms[2].name, "neighbour_loss.smooth");
  EXPECT_DOUBLE_EQ(terms[1].weight, 0.5);
  EXPECT_DOUBLE_EQ(terms[2].weight, 0.25);
  // By hand: square = 2 · (5 + 4 + 9) / 3 = 12; sum_x = 4; smooth = (|(-1,-2,2)| + |(3,0,-2)|) / 2
  // = (3 + √13) / 2; total = 12 + 0.5 · 4 + 0.25 · (3 + √13) / 2.
  EXPECT_NEAR(terms[0].value.item<double>(), 12.0, 1e-5);
  EXPECT_NEAR(terms[1].value.item<double>(), 4.0, 1e-6);
  EXPECT_NEAR(terms[2].value.item<double>(), (3.0 + std::sqrt(13.0)) / 2.0, 1e-5);
  const torch::Tensor total = TotalLoss(terms);
  EXPECT_NEAR(total.item<double>(), 12.0 + 2.0 + 0.25 * (3.0 + std::sqrt(13.0)) / 2.0, 1e-5);

  // The gradient equals the weighted sum of the parts' gradients, computed separately.
  const torch::Tensor grad = torch::autograd::grad({total}, {flow})[0];
  SquareLoss square(ScaleOptions().scale(2));
  NeighbourLoss neighbour{ScaleOptions()};
  const torch::Tensor separate =
      TotalLoss(square.Compute(batch, {flow})) + 0.25 * TotalLoss(neighbour.Compute(batch, {flow}));
  const torch::Tensor expected = torch::autograd::grad({separate}, {flow})[0];
  EXPECT_TRUE(torch::allclose(grad, expected, 1e-6, 1e-6)) << grad << expected;
}

TEST(Objective, NeedsAreMergedAndASinglePartIsThePluginItself) {
  auto objective = CreateObjective(
      TestRegistry(),
      {{"square_loss", Options("{}"), 1.0, "a"}, {"neighbour_loss", Options("{}"), 1.0, "b"}});
  const SupervisorNeeds needs = objective->Needs();
  EXPECT_EQ(needs.frames, (std::vector<int>{-1, 1}));
  EXPECT_TRUE(needs.dynamic_labels);
  EXPECT_FALSE(needs.cluster_labels);
  EXPECT_TRUE(NeedsLabels(needs));
  EXPECT_FALSE(NeedsLabels(
      CreateObjective(TestRegistry(), {{"neighbour_loss", Options("{}"), 1.0, "b"}})->Needs()));

  auto single = CreateObjective(TestRegistry(), {{"square_loss", Options("{}"), 1.0, "a"}});
  EXPECT_NE(dynamic_cast<SquareLoss*>(single.get()), nullptr)
      << "one part of weight 1 is not wrapped";
  Batch batch;
  batch.windows.resize(1);
  EXPECT_EQ(single->Compute(batch, {torch::ones({2, 3})})[0].name, "square") << "names unchanged";
  auto weighted = CreateObjective(TestRegistry(), {{"square_loss", Options("{}"), 3.0, "a"}});
  const auto terms = weighted->Compute(batch, {torch::ones({2, 3})});
  EXPECT_EQ(terms[0].name, "square_loss.square");
  EXPECT_DOUBLE_EQ(terms[0].weight, 3.0);
  EXPECT_EQ(DescribeObjective({{"teflow", {}, 1.0, ""}, {"smoothness", {}, 0.1, ""}}),
            "teflow + 0.1 × smoothness");
}

TEST(Objective, BadWeightsAndARepeatedSupervisorAreConfigErrorsNamingThePlace) {
  const std::string weight = test::ErrorOf<ConfigError>([] {
    CreateObjective(TestRegistry(),
                    {{"square_loss", Options("{}"), 1.0, "a"},
                     {"neighbour_loss", Options("{}"), -1.0, "x.yaml:7:9"}});
  });
  EXPECT_NE(
      weight.find("x.yaml:7:9: supervisor/neighbour_loss: weight -1; a weight is finite and >= 0"),
      std::string::npos)
      << weight;
  const std::string twice = test::ErrorOf<ConfigError>([] {
    CreateObjective(TestRegistry(),
                    {{"square_loss", Options("{}"), 1.0, "x.yaml:2:9"},
                     {"square_loss", Options("{}"), 1.0, "--add"}});
  });
  EXPECT_NE(
      twice.find("--add: supervisor/square_loss is already part of the objective (x.yaml:2:9)"),
      std::string::npos)
      << twice;
  EXPECT_THROW(CreateObjective(TestRegistry(), {}), ConfigError);
  EXPECT_THROW(CreateObjective(TestRegistry(), {{"no_such_loss", Options("{}"), 1.0, "a"}}),
               PluginNotFoundError);
}

}  // namespace
}  // namespace teflow
