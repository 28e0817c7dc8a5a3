// The `adam` optimizer (MakeOptimizer, the fused update of src/train/fused_adam.hpp) against
// torch::optim::Adam: the same parameters and moments within float rounding over 25 steps on
// tensors of many sizes (one of them spanning several parallel blocks), a parameter without a
// gradient left alone, checkpoints that load from one into the other and train on alike, and the
// cases it hands to Adam::step unchanged (a non-contiguous parameter) equal to the last bit.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <sstream>
#include <vector>

#include "teflow/train/optimizer_factory.hpp"

namespace teflow {
namespace {

std::vector<torch::Tensor> Parameters(const std::vector<std::vector<int64_t>>& shapes, int seed) {
  torch::manual_seed(seed);
  std::vector<torch::Tensor> out;
  for (const auto& shape : shapes) out.push_back(torch::randn(shape).requires_grad_(true));
  return out;
}

std::vector<torch::Tensor> Copies(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& p : params) out.push_back(p.detach().clone().requires_grad_(true));
  return out;
}

// The same random gradients on both sets (grads of scale 1e-3 … 1, as a network's vary).
void SetGradients(std::vector<torch::Tensor>& a, std::vector<torch::Tensor>& b, int step) {
  torch::manual_seed(1000 + step);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const torch::Tensor g =
        torch::randn(a[i].sizes()) * std::pow(10.0, -static_cast<double>(i % 4));
    a[i].mutable_grad() = g.clone();
    b[i].mutable_grad() = g.clone();
  }
}

void ExpectClose(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(torch::allclose(a[i], b[i], 1e-5, 1e-6))
        << "parameter " << i << ": max difference " << (a[i] - b[i]).abs().max().item<float>();
}

const std::vector<std::vector<int64_t>> kShapes = {{3}, {17, 5}, {1000}, {70000}, {8, 8, 3, 3}};

TEST(FusedAdam, EqualsLibTorchsAdamWithinFloatRounding) {
  std::vector<torch::Tensor> fused = Parameters(kShapes, 1), reference = Copies(fused);
  auto optimizer = MakeOptimizer("adam", fused, 2e-3);
  torch::optim::Adam adam(reference, torch::optim::AdamOptions(2e-3));
  for (int step = 0; step < 25; ++step) {
    SetGradients(fused, reference, step);
    optimizer->step();
    adam.step();
  }
  ExpectClose(fused, reference);
  // The parameters moved (by about lr per step), so the comparison above is not of two no-ops.
  const std::vector<torch::Tensor> start = Parameters(kShapes, 1);
  EXPECT_GT((fused[3] - start[3]).abs().mean().item<float>(), 1e-3);
}

TEST(FusedAdam, LeavesAParameterWithoutGradientAlone) {
  std::vector<torch::Tensor> params = Parameters({{4}, {6}}, 2);
  const torch::Tensor before = params[1].detach().clone();
  auto optimizer = MakeOptimizer("adam", params, 1e-2);
  params[0].mutable_grad() = torch::ones({4});
  optimizer->step();
  EXPECT_TRUE(torch::equal(params[1], before));
  EXPECT_EQ(optimizer->state().size(), 1u);  // a state only for the parameter that was updated
  // The first step of Adam moves every element by lr·sign(g) (bias-corrected m / √v = ±1).
  EXPECT_TRUE(torch::allclose(
      params[0] - Parameters({{4}, {6}}, 2)[0], torch::full({4}, -1e-2), 1e-5, 1e-6));
}

TEST(FusedAdam, CheckpointsLoadIntoLibTorchsAdamAndTrainOnAlike) {
  std::vector<torch::Tensor> fused = Parameters(kShapes, 3);
  auto optimizer = MakeOptimizer("adam", fused, 1e-3);
  std::vector<torch::Tensor> unused = Copies(fused);
  for (int step = 0; step < 5; ++step) {
    SetGradients(fused, unused, step);
    optimizer->step();
  }
  std::vector<torch::Tensor> reference = Copies(fused);
  torch::optim::Adam adam(reference, torch::optim::AdamOptions(1e-3));
  std::stringstream buffer;
  {
    torch::serialize::OutputArchive archive;
    optimizer->save(archive);
    archive.save_to(buffer);
  }
  {
    torch::serialize::InputArchive archive;
    archive.load_from(buffer);
    adam.load(archive);
  }
  for (int step = 5; step < 12; ++step) {
    SetGradients(fused, reference, step);
    optimizer->step();
    adam.step();
  }
  ExpectClose(fused, reference);
}

TEST(FusedAdam, HandsOtherLayoutsToAdamStepUnchanged) {
  torch::manual_seed(4);
  std::vector<torch::Tensor> fused{
      torch::randn({5, 4}).t().requires_grad_(true)};  // not contiguous
  ASSERT_FALSE(fused[0].is_contiguous());
  std::vector<torch::Tensor> reference{fused[0].detach().clone().requires_grad_(true)};
  auto optimizer = MakeOptimizer("adam", fused, 1e-2);
  torch::optim::Adam adam(reference, torch::optim::AdamOptions(1e-2));
  for (int step = 0; step < 3; ++step) {
    SetGradients(fused, reference, step);
    optimizer->step();
    adam.step();
  }
  EXPECT_TRUE(torch::equal(fused[0], reference[0]));
}

}  // namespace
}  // namespace teflow
