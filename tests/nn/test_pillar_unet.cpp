// The dense pillar U-Net (teflow/nn/pillar_unet.hpp): parameter counts against a count by hand
// and the reference module's, the decoder block on a hand-computed bilinear upsampling, the norm
// skipped on a 1×1 output, shapes, finite-difference gradients, and the pseudo-image scatter /
// gather with its errors, and the dense pillar trunk against its pieces called one by one.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <string>

#include "teflow/core/error.hpp"
#include "teflow/nn/dense_pillars.hpp"
#include "teflow/nn/pillar_unet.hpp"
#include "teflow/testing/backbone_conformance.hpp"

namespace {

using teflow::sparse::PillarUNet;
using teflow::sparse::PillarUNetOptions;

/// The block's parameters counted from its description, independently of the module.
int64_t CountByHand(const PillarUNetOptions& o) {
  auto conv = [](int64_t in, int64_t out, int64_t k) { return in * out * k * k + out; };
  auto norm = [](int64_t c) { return 2 * c; };
  int64_t n = 0, in = o.in_channels;
  for (int k = 0; k < 3; ++k) {
    n += conv(in, o.widths[k], 3) + norm(o.widths[k]);
    n += (o.depths[k] - 1) * (conv(o.widths[k], o.widths[k], 3) + norm(o.widths[k]));
    in = o.widths[k];
  }
  auto skip = [&](int64_t c_in, int64_t c) {
    return conv(c_in, c, 1) + conv(c, c, 1) + conv(2 * c, c, 3) + conv(c, c, 3);
  };
  const int64_t f = o.frames;
  n += skip(f * o.widths[2], f * o.widths[1]) + skip(f * o.widths[1], f * o.widths[0]) +
       skip(f * o.widths[0], f * o.in_channels);
  n += conv(f * o.in_channels, f * o.in_channels, 3);
  return n;
}

PillarUNetOptions Small(int64_t frames) {
  PillarUNetOptions o;
  o.frames = frames;
  o.in_channels = 3;
  o.widths = {4, 5, 6};
  o.depths = {1, 2, 1};
  return o;
}

TEST(PillarUNet, ParameterCountsEqualTheReferences) {
  // 6,810,944 and 10,083,552: OpenSceneFlow's FastFlow3DUNet and UNetThreeFrame instantiated in
  // PyTorch 1.13 outside the project and their parameters summed (docs/sparse-convolution.md).
  PillarUNetOptions two;
  PillarUNetOptions three;
  three.frames = 3;
  EXPECT_EQ(CountByHand(two), 6810944);
  EXPECT_EQ(teflow::testing::ParameterCount(*PillarUNet(two)), 6810944);
  EXPECT_EQ(CountByHand(three), 10083552);
  EXPECT_EQ(teflow::testing::ParameterCount(*PillarUNet(three)), 10083552);
  for (int64_t f : {1, 2, 3})
    EXPECT_EQ(teflow::testing::ParameterCount(*PillarUNet(Small(f))), CountByHand(Small(f))) << f;
}

TEST(PillarUNet, OutputHasTheFramesChannelsAtTheInputSize) {
  torch::manual_seed(3);
  for (int64_t f : {2, 3}) {
    PillarUNet net(Small(f));
    std::vector<torch::Tensor> images;
    for (int64_t i = 0; i < f; ++i) images.push_back(torch::randn({2, 3, 16, 24}));
    const torch::Tensor out = net->forward(images);
    EXPECT_EQ(out.sizes(), (std::vector<int64_t>{2, 3 * f, 16, 24}));
    EXPECT_EQ(net->output_channels(), 3 * f);
    net->eval();
    EXPECT_TRUE(torch::isfinite(net->forward(images)).all().item<bool>());
  }
}

TEST(PillarUNet, TheInputsReachTheLastLevelInTheFramesOrder) {
  // With the last decoder block and the output convolution set to pass B* (the inputs,
  // concatenated) and cut the coarser levels, the output is B*: frame 0's channels first.
  torch::manual_seed(4);
  PillarUNet net(Small(2));
  torch::NoGradGuard no_grad;
  for (auto& p : net->decode_f->parameters()) p.zero_();
  for (auto& p : net->output->parameters()) p.zero_();
  // decode_f: lateral = identity on B* (6 channels), merge passes the lateral half, refine passes.
  for (int64_t c = 0; c < 6; ++c) {
    net->decode_f->lateral->weight[c][c][0][0] = 1;
    net->decode_f->merge->weight[c][6 + c][1][1] = 1;
    net->decode_f->refine->weight[c][c][1][1] = 1;
    net->output->weight[c][c][1][1] = 1;
  }
  const torch::Tensor a = torch::randn({1, 3, 8, 8}), b = torch::randn({1, 3, 8, 8});
  const torch::Tensor out = net->forward({a, b});
  EXPECT_TRUE(torch::allclose(out, torch::cat({a, b}, 1), 1e-6, 1e-6));
  const torch::Tensor swapped = net->forward({b, a});
  EXPECT_TRUE(torch::allclose(swapped, torch::cat({b, a}, 1), 1e-6, 1e-6));
}

TEST(UpsampleSkip, BilinearUpsamplingByHand) {
  teflow::sparse::UpsampleSkip up(1, 1);
  torch::NoGradGuard no_grad;
  for (auto& p : up->parameters()) p.zero_();
  up->reduce->weight.fill_(1);
  up->lateral->weight.fill_(1);
  up->merge->weight[0][0][1][1] = 1;  // pass the upsampled half
  up->refine->weight[0][0][1][1] = 1;
  const torch::Tensor a = torch::tensor({1.f, 2.f, 3.f, 4.f}).view({1, 1, 2, 2});
  const torch::Tensor b = torch::zeros({1, 1, 4, 4});
  // align_corners false: output pixel i samples input (i + 0.5) / 2 − 0.5, clamped at the border.
  const torch::Tensor row = torch::tensor({1.f, 1.25f, 1.75f, 2.f});
  const torch::Tensor expected =
      torch::stack({row, row + 0.5f, row + 1.5f, row + 2.f}).view({1, 1, 4, 4});
  EXPECT_TRUE(torch::allclose(up(a, b), expected, 1e-6, 1e-6)) << up(a, b);
  // The lateral half alone: b comes through.
  up->merge->weight.zero_();
  up->merge->weight[0][1][1][1] = 1;
  const torch::Tensor c = torch::arange(16, torch::kFloat).view({1, 1, 4, 4});
  EXPECT_TRUE(torch::allclose(up(a, c), c, 1e-6, 1e-6));
}

TEST(ConvNormGelu, TheNormIsSkippedOnAOneByOneOutput) {
  torch::manual_seed(5);
  teflow::sparse::ConvNormGelu layer(2, 3, 3, 2, 1);
  const torch::Tensor x = torch::randn({2, 2, 2, 2});  // stride 2, padding 1 → 1 × 1
  const torch::Tensor plain = torch::gelu(layer->conv(x));
  EXPECT_TRUE(torch::allclose(layer(x), plain, 1e-6, 1e-6));
  const torch::Tensor y = torch::randn({2, 2, 4, 4});  // → 2 × 2: normalised over B, H, W
  const torch::Tensor z = layer->conv(y);
  const torch::Tensor mean = z.mean({0, 2, 3}, true);
  const torch::Tensor var = z.var({0, 2, 3}, false, true);
  const torch::Tensor by_hand = torch::gelu((z - mean) / torch::sqrt(var + 1e-5));
  EXPECT_TRUE(torch::allclose(layer(y), by_hand, 1e-5, 1e-5));
}

TEST(PillarUNet, GradientsMatchFiniteDifferences) {
  torch::manual_seed(6);
  PillarUNet net(Small(2));
  net->to(torch::kDouble);
  const torch::Tensor a = torch::randn({2, 3, 8, 8}, torch::kDouble).requires_grad_();
  const torch::Tensor b = torch::randn({2, 3, 8, 8}, torch::kDouble);
  const torch::Tensor probe = torch::randn({2, 6, 8, 8}, torch::kDouble);
  auto loss = [&] { return (net->forward({a, b}) * probe).sum(); };
  loss().backward();
  const torch::Tensor w = net->encoder[1]->as<torch::nn::Sequential>()->ptr(1)->parameters()[0];
  const torch::Tensor m = net->decode_r->merge->weight;
  torch::NoGradGuard no_grad;
  const double h = 1e-6;
  auto check = [&](const torch::Tensor& t, int64_t flat, const std::string& what) {
    const double analytic = t.grad().view(-1)[flat].item<double>();
    const double v = t.view(-1)[flat].item<double>();
    t.view(-1)[flat] = v + h;
    const double up = loss().item<double>();
    t.view(-1)[flat] = v - h;
    const double down = loss().item<double>();
    t.view(-1)[flat] = v;
    const double numeric = (up - down) / (2 * h);
    EXPECT_NEAR(analytic, numeric, 1e-5 * (1 + std::abs(numeric))) << what << " " << flat;
  };
  for (int64_t i : {0, 17, 100, 383}) check(a, i, "input");
  for (int64_t i : {0, 13, 101}) check(w, i, "encoder stage 2 weight");
  for (int64_t i : {2, 77}) check(m, i, "decoder merge weight");
}

TEST(PillarUNet, BadInputsAreNamed) {
  PillarUNet net(Small(2));
  const torch::Tensor ok = torch::zeros({1, 3, 8, 8});
  auto message = [&](const std::vector<torch::Tensor>& images) {
    try {
      net->forward(images);
    } catch (const teflow::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({ok}).find("expected 2 pseudo-images, got 1"), std::string::npos);
  EXPECT_NE(message({ok, torch::zeros({1, 3, 12, 8})}).find("divisible by 8"), std::string::npos);
  EXPECT_NE(message({ok, torch::zeros({1, 4, 8, 8})}).find("pseudo-image 1 is [1, 4, 8, 8]"),
            std::string::npos);
  PillarUNetOptions bad = Small(2);
  bad.depths[1] = 0;
  EXPECT_THROW(PillarUNet{bad}.ptr(), teflow::Error);
}

TEST(PseudoImage, ScatterAndGatherByHand) {
  const torch::Tensor features = torch::tensor({1.f, 10.f, 2.f, 20.f, 3.f, 30.f}).view({3, 2});
  const torch::Tensor coords = torch::tensor({0, 0, 0, 3, 1, 0, 2, 2, 0}, torch::kInt).view({3, 3});
  const torch::Tensor image = teflow::sparse::ScatterPseudoImage(features, coords, 3, 4);
  ASSERT_EQ(image.sizes(), (std::vector<int64_t>{2, 3, 4}));
  EXPECT_EQ(image[0][0][0].item<float>(), 1.f);   // (x 0, y 0)
  EXPECT_EQ(image[1][1][3].item<float>(), 20.f);  // (x 3, y 1): row y, column x
  EXPECT_EQ(image[0][2][2].item<float>(), 3.f);
  EXPECT_EQ(image.abs().sum().item<float>(), 66.f);  // nothing else written
  const torch::Tensor back = teflow::sparse::GatherPseudoImage(image, coords);
  EXPECT_TRUE(torch::equal(back, features));
  // Gradients flow through both.
  const torch::Tensor f = features.clone().requires_grad_();
  teflow::sparse::GatherPseudoImage(teflow::sparse::ScatterPseudoImage(f, coords, 3, 4), coords)
      .sum()
      .backward();
  EXPECT_TRUE(torch::equal(f.grad(), torch::ones_like(features)));
}

TEST(PseudoImage, BatchGatherEqualsEachImagesGatherAndKeepsTheGradientChannelsLast) {
  torch::manual_seed(9);
  const torch::Tensor images =
      torch::randn({2, 3, 4, 5}).contiguous(torch::MemoryFormat::ChannelsLast).requires_grad_();
  const std::vector<torch::Tensor> coords = {
      torch::tensor({0, 0, 4, 3, 2, 1, 4, 3}, torch::kInt).view({4, 2}),
      torch::tensor({1, 2}, torch::kInt).view({1, 2})};
  const std::vector<torch::Tensor> both = teflow::sparse::GatherPseudoImages(images, coords);
  ASSERT_EQ(both.size(), 2u);
  for (int64_t s = 0; s < 2; ++s) {
    EXPECT_TRUE(torch::equal(both[static_cast<std::size_t>(s)],
                             teflow::sparse::GatherPseudoImage(images[s], coords[s])));
  }
  // Image 0, pixel (x 4, y 3) is read twice: its gradient is 2 there; image 1 only at (1, 2).
  (both[0].sum() + both[1].sum()).backward();
  EXPECT_EQ(images.grad()[0][1][3][4].item<float>(), 2.f);
  EXPECT_EQ(images.grad()[1][2][2][1].item<float>(), 1.f);
  EXPECT_EQ(images.grad().sum().item<float>(), 3.f * 5.f);
  EXPECT_TRUE(images.grad().is_contiguous(torch::MemoryFormat::ChannelsLast));
  EXPECT_THROW(teflow::sparse::GatherPseudoImages(images, {coords[0]}), teflow::Error);
}

TEST(PseudoImage, OutOfGridAndRepeatedPillarsAreErrors) {
  const torch::Tensor f = torch::ones({2, 1});
  EXPECT_THROW(teflow::sparse::ScatterPseudoImage(
                   f, torch::tensor({0, 0, 4, 0}, torch::kInt).view({2, 2}), 3, 4),
               teflow::Error);
  EXPECT_THROW(teflow::sparse::ScatterPseudoImage(
                   f, torch::tensor({1, 1, 1, 1}, torch::kInt).view({2, 2}), 3, 4),
               teflow::Error);
  EXPECT_THROW(teflow::sparse::GatherPseudoImage(torch::zeros({1, 3, 4}),
                                                 torch::tensor({0, 3}, torch::kInt).view({1, 2})),
               teflow::Error);
}

TEST(DensePillarNet, EqualsItsPiecesCalledOneByOne) {
  torch::manual_seed(8);
  const auto grid = teflow::sparse::VoxelGrid::FromOptions(
      {0.6, 0.6, 6.0}, {-19.2, -19.2, -3.0, 19.2, 19.2, 3.0}, "test");
  teflow::sparse::DensePillarNet trunk(grid, std::vector<int>{-1, 0, 1}, 4, Small(3), "test");
  EXPECT_EQ(trunk->channels(), 12);
  const teflow::Batch batch = teflow::testing::SynthWindows(1);
  trunk->eval();
  const auto out = trunk->forward(batch);
  ASSERT_EQ(out.size(), batch.size());
  // The U-Net's batch: every window's images, each frame's encoded on its own.
  std::vector<torch::Tensor> all_images(3);
  for (int f = 0; f < 3; ++f) {
    std::vector<torch::Tensor> per_window;
    for (const teflow::Window& v : batch.windows) {
      const int offset = f - 1;
      const auto e = trunk->encoder->forward(
          offset == 0 ? v.points : teflow::RequireFrame(v, offset, "test").points);
      per_window.push_back(
          teflow::sparse::ScatterPseudoImage(e.voxel_features, e.voxel_coords, 64, 64));
    }
    all_images[f] = torch::stack(per_window);
  }
  const torch::Tensor unet_out = trunk->unet->forward(all_images);
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const teflow::Window& w = batch.windows[s];
    const int64_t row = static_cast<int64_t>(s);
    const torch::Tensor images =
        torch::cat({all_images[0][row], all_images[1][row], all_images[2][row]}, 0);
    const auto e0 = trunk->encoder->forward(w.points);
    const torch::Tensor pillar = e0.voxel_coords.index_select(0, e0.kept_voxel);
    const auto& p = out[s];
    ASSERT_EQ(p.images.sizes(), (std::vector<int64_t>{e0.kept.size(0), 12}));
    EXPECT_TRUE(torch::equal(p.kept, e0.kept));
    EXPECT_TRUE(
        torch::allclose(p.images, teflow::sparse::GatherPseudoImage(images, pillar), 1e-5, 1e-6));
    const torch::Tensor unet = unet_out[row];
    EXPECT_TRUE(
        torch::allclose(p.grid, teflow::sparse::GatherPseudoImage(unet, pillar), 1e-5, 1e-6));
    // Offsets: the point minus its pillar's centre, by hand; within half a pillar in x and y.
    const torch::Tensor points = w.points.index_select(0, e0.kept);
    const torch::Tensor centre = pillar.to(torch::kFloat) * torch::tensor({0.6f, 0.6f, 6.0f}) +
                                 torch::tensor({-19.2f + 0.3f, -19.2f + 0.3f, -3.0f + 3.0f});
    EXPECT_TRUE(torch::allclose(p.offsets, points - centre, 1e-5, 1e-5));
    EXPECT_LE(p.offsets.slice(1, 0, 2).abs().max().item<float>(), 0.3f + 1e-5f);
  }
}

TEST(DensePillarNet, PillarsAndFrameTAreRequired) {
  const auto voxels = teflow::sparse::VoxelGrid::FromOptions(
      {0.6, 0.6, 0.6}, {-19.2, -19.2, -3.0, 19.2, 19.2, 3.0}, "test");
  EXPECT_THROW(
      teflow::sparse::DensePillarNet(voxels, std::vector<int>{0, 1}, 4, Small(2), "backbone/x"),
      teflow::ConfigError);
  const auto pillars = teflow::sparse::VoxelGrid::FromOptions(
      {0.6, 0.6, 6.0}, {-19.2, -19.2, -3.0, 19.2, 19.2, 3.0}, "test");
  EXPECT_THROW(
      teflow::sparse::DensePillarNet(pillars, std::vector<int>{-1, 1}, 4, Small(2), "backbone/x"),
      teflow::ConfigError);
}

}  // namespace
