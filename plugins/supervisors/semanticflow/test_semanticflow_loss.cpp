// supervisor/semanticflow on a hand-built window (a cluster of 300 points moving +1 m sideways
// among static points, as supervisor/seflow's test): the term names and default weights, the SeFlow
// terms at zero and perfect predictions, the mask terms equal to teflow/losses'
// instance_mask_terms on the window's own labels, the sum over windows, gradients reaching the
// flow and the masks, the targets without masks, and the errors without the extra output.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "teflow/losses/instance_mask_terms.hpp"

namespace {

std::shared_ptr<teflow::Supervisor> Make(const std::string& yaml) {
  teflow::PluginLoader::Global().LoadLibrary(TEFLOW_PLUGIN_FILE);
  return teflow::Registry::Global().Create<teflow::Supervisor>(
      "semanticflow", teflow::ParseYaml(yaml, "test.yaml"));
}

teflow::Window Sideways(int64_t n = 300, int64_t m = 400) {
  torch::manual_seed(0);
  const torch::Tensor cluster =
      torch::stack({torch::linspace(0, 3, n), torch::full({n}, 5.0), torch::zeros({n})}, 1);
  const torch::Tensor still = torch::rand({m, 3}) * 20 - 10 + torch::tensor({0.f, -15.f, 0.f});
  teflow::Window w;
  w.points = torch::cat({cluster, still});
  w.dynamic = torch::cat({torch::ones({n}, torch::kBool), torch::zeros({m}, torch::kBool)});
  w.cluster = torch::cat({torch::ones({n}, torch::kInt64), torch::zeros({m}, torch::kInt64)});
  teflow::WindowFrame next;
  next.offset = 1;
  next.points = torch::cat({cluster + torch::tensor({0.f, 1.f, 0.f}), still});
  next.dynamic = w.dynamic.clone();
  w.frames = {next};
  return w;
}

std::map<std::string, double> Values(const std::vector<teflow::LossTerm>& terms) {
  std::map<std::string, double> out;
  for (const auto& t : terms) out[t.name] = t.value.item<double>();
  return out;
}

teflow::ExtraOutputs Masks(std::vector<torch::Tensor> m) { return {{"instance_masks", m}}; }

torch::Tensor RandomMasks(int64_t n, int64_t k, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::softmax(torch::randn({n, k}) * 2, 1);
}

TEST(SemanticFlowLoss, TermsWeightsAndTheSeflowTermsAtZeroAndPerfectPredictions) {
  auto loss = Make("{}");
  EXPECT_EQ(loss->Needs().extra_outputs, std::vector<std::string>{"instance_masks"});
  EXPECT_TRUE(loss->Needs().cluster_labels);
  teflow::Batch one;
  one.windows = {Sideways()};
  const torch::Tensor masks = RandomMasks(700, 8, 1);
  const auto terms = loss->ComputeWithExtras(one, {torch::zeros({700, 3})}, Masks({masks}));
  std::vector<std::string> names;
  std::vector<double> weights;
  for (const auto& t : terms) {
    names.push_back(t.name);
    weights.push_back(t.weight);
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"chamfer",
                                      "dynamic_chamfer",
                                      "static_flow",
                                      "dynamic_cluster",
                                      "rigid",
                                      "smooth",
                                      "mask",
                                      "bf_mask",
                                      "fg_consistent"}));
  EXPECT_EQ(weights, (std::vector<double>{1, 1, 1, 1, 1, 0.5, 0, 0.1, 5}));
  const auto zero = Values(terms);
  EXPECT_NEAR(zero.at("dynamic_cluster"), 1.0, 1e-6);  // ‖0 − (0, 1, 0)‖ for every cluster point
  EXPECT_GT(zero.at("chamfer"), 0.0);
  EXPECT_EQ(zero.at("static_flow"), 0.0);
  torch::Tensor perfect = torch::zeros({700, 3});
  perfect.slice(0, 0, 300).select(1, 1).fill_(1.0);
  // One-hot masks (the cluster in slot 1, the rest background) and the perfect flow: the SeFlow
  // terms and the rigid term vanish.
  torch::Tensor hard = torch::zeros({700, 8});
  hard.slice(0, 0, 300).select(1, 1).fill_(1.0);
  hard.slice(0, 300).select(1, 0).fill_(1.0);
  const auto ideal = Values(loss->ComputeWithExtras(one, {perfect}, Masks({hard})));
  for (const char* name : {"chamfer", "dynamic_chamfer", "static_flow", "dynamic_cluster", "rigid"})
    EXPECT_NEAR(ideal.at(name), 0.0, 1e-5) << name;
}

TEST(SemanticFlowLoss, MaskTermsAreTheLibrarysOnTheWindowsLabelsSummedOverWindows) {
  auto loss = Make("{}");
  const teflow::Window w = Sideways();
  const torch::Tensor f = torch::randn({700, 3}) * 0.2;
  const torch::Tensor masks = RandomMasks(700, 8, 2);
  teflow::Batch one, two;
  one.windows = {w};
  two.windows = {w, w};
  const auto single = Values(loss->ComputeWithExtras(one, {f}, Masks({masks})));
  const torch::Tensor labels = teflow::InstanceSlotLabels(w, 8);
  EXPECT_NEAR(single.at("rigid"), teflow::RigidMaskTerm(w.points, f, masks).item<double>(), 1e-6);
  EXPECT_NEAR(
      single.at("smooth"), teflow::MaskSmoothnessTerm(w.points, masks).item<double>(), 1e-6);
  EXPECT_NEAR(single.at("mask"), teflow::MaskFocalTerm(masks, labels).item<double>(), 1e-6);
  EXPECT_NEAR(
      single.at("bf_mask"), teflow::BackgroundFocalTerm(masks, labels).item<double>(), 1e-6);
  EXPECT_NEAR(single.at("fg_consistent"),
              teflow::ForegroundConsistencyTerm(w.points, masks).item<double>(),
              1e-6);
  // Every term of two equal windows is twice the one window's (the reference sums its samples).
  for (const auto& [name, value] :
       Values(loss->ComputeWithExtras(two, {f, f}, Masks({masks, masks}))))
    EXPECT_NEAR(value, 2 * single.at(name), 1e-5 + 1e-5 * std::abs(value)) << name;
}

TEST(SemanticFlowLoss, GradientsReachTheFlowAndTheMasks) {
  auto loss = Make("{}");
  teflow::Batch one;
  one.windows = {Sideways()};
  const torch::Tensor f = (torch::randn({700, 3}) * 0.2).requires_grad_(true);
  const torch::Tensor logits = torch::randn({700, 8}).requires_grad_(true);
  teflow::TotalLoss(loss->ComputeWithExtras(one, {f}, Masks({torch::softmax(logits, 1)})))
      .backward();
  EXPECT_GT(f.grad().abs().max().item<double>(), 0.0);
  EXPECT_GT(logits.grad().abs().max().item<double>(), 0.0);
  EXPECT_TRUE(torch::isfinite(logits.grad()).all().item<bool>());
}

TEST(SemanticFlowLoss, TargetsNeedNoMasksAndTheTermsRefuseToRunWithout) {
  auto loss = Make("{}");
  teflow::Batch one;
  one.windows = {Sideways()};
  const auto clusters = loss->Targets(one, {torch::zeros({700, 3})});
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].points, 300);
  EXPECT_NEAR(clusters[0].target[1], 1.0, 1e-6);
  EXPECT_THROW(loss->Compute(one, {torch::zeros({700, 3})}), teflow::ConfigError);
  EXPECT_THROW(loss->ComputeWithExtras(one, {torch::zeros({700, 3})}, {}), teflow::ShapeError);
  EXPECT_THROW(
      loss->ComputeWithExtras(one, {torch::zeros({700, 3})}, Masks({torch::ones({700, 1})})),
      teflow::ShapeError);
  EXPECT_THROW(Make("{weights: {rigid: -1}}"), teflow::ConfigError);
  EXPECT_THROW(Make("{fg_max_points: 1}"), teflow::ConfigError);
}

}  // namespace
