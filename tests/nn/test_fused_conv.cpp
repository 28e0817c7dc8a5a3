// The fused CPU sparse convolution (ConvBackend::kCpuFused) against the per-offset
// gather–GEMM–scatter path (kCpuGemm): submanifold, strided and inverse convolutions, forward
// values and the gradients of features and weights, at every specialised output width (8, 16, 32,
// 64 and wider multiples), a width the SIMD kernels do not take (the generic fallback), and on
// every instruction-set variant this CPU runs (forced in turn), on random sites and on the sites
// of a real KITTI scan. Tolerance: 1e-5 of the largest magnitude of each compared tensor.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <string>

#include "kitti_sequence.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/kitti.hpp"
#include "teflow/nn/conv_profile.hpp"
#include "teflow/nn/kernel_isa.hpp"
#include "teflow/nn/sparse_conv.hpp"

namespace {

using teflow::sparse::ConvBackend;
using teflow::sparse::KernelIsa;
using teflow::sparse::Rulebook;
using teflow::sparse::SparseTensor;

SparseTensor RandomSites(const std::vector<int64_t>& shape,
                         int64_t batch,
                         double density,
                         int64_t channels,
                         uint64_t seed) {
  torch::manual_seed(seed);
  std::vector<int64_t> full = {batch};
  full.insert(full.end(), shape.begin(), shape.end());
  const torch::Tensor coords = torch::nonzero(torch::rand(full) < density).to(torch::kInt32);
  return SparseTensor::Create(torch::randn({coords.size(0), channels}), coords, shape, batch);
}

// The voxels of the first scan of the real KITTI sequence at 0.3 m over ±38.4 m × [−3, 3] m,
// as one batch element (about the `cpu` profile's grid); undefined coords when the data is absent.
SparseTensor KittiSites(int64_t channels) {
  const std::string folder = teflow_tests::KittiSequenceDir();
  if (!std::filesystem::exists(folder)) return {};
  const teflow::KittiSequence scene(folder);
  const torch::Tensor p = scene.Read(0).points;
  const torch::Tensor lo = torch::tensor({-38.4f, -38.4f, -3.0f});
  const torch::Tensor v = ((p - lo) / 0.3).floor().to(torch::kInt64);
  const std::vector<int64_t> shape = {256, 256, 20};
  const torch::Tensor inside = (v.select(1, 0) >= 0) & (v.select(1, 0) < 256) &
                               (v.select(1, 1) >= 0) & (v.select(1, 1) < 256) &
                               (v.select(1, 2) >= 0) & (v.select(1, 2) < 20);
  const torch::Tensor kept = v.index({inside});
  const torch::Tensor keys = std::get<0>(torch::_unique(
      (kept.select(1, 0) * 256 + kept.select(1, 1)) * 20 + kept.select(1, 2), /*sorted=*/true));
  const torch::Tensor coords = torch::stack({torch::zeros_like(keys),
                                             keys.div(256 * 20, "floor"),
                                             keys.div(20, "floor").remainder(256),
                                             keys.remainder(20)},
                                            1)
                                   .to(torch::kInt32);
  torch::manual_seed(21);
  return SparseTensor::Create(torch::randn({coords.size(0), channels}), coords, shape, 1);
}

struct Result {
  torch::Tensor out, dx, dw;
};

Result Apply(const torch::Tensor& x0,
             const torch::Tensor& w0,
             const torch::Tensor& probe,
             const Rulebook& rb,
             ConvBackend backend) {
  torch::Tensor x = x0.detach().clone().requires_grad_(true),
                w = w0.detach().clone().requires_grad_(true);
  torch::Tensor out = teflow::sparse::ApplyRulebook(x, w, rb, backend);
  (out * probe).sum().backward();
  return {out.detach(), x.grad(), w.grad()};
}

double RelativeError(const torch::Tensor& a, const torch::Tensor& b) {
  const double scale = std::max(b.abs().max().item<double>(), 1e-30);
  return (a - b).abs().max().item<double>() / scale;
}

void ExpectSame(const Result& fused, const Result& gemm, const std::string& what) {
  EXPECT_LT(RelativeError(fused.out, gemm.out), 1e-5) << what << ": forward";
  EXPECT_LT(RelativeError(fused.dx, gemm.dx), 1e-5) << what << ": dx";
  EXPECT_LT(RelativeError(fused.dw, gemm.dw), 1e-5) << what << ": dw";
}

// Runs `body` once per variant this CPU has, forced, and restores the automatic choice.
template <class F>
void ForEachIsa(F body) {
  for (KernelIsa isa : teflow::sparse::AvailableKernelIsas()) {
    teflow::sparse::ForceKernelIsa(isa);
    body(teflow::sparse::KernelIsaName(isa));
  }
  teflow::sparse::ForceKernelIsa(KernelIsa::kAuto);
}

// (C_in, C_out): each specialised panel width, the concatenated decoder input (40 → 8), wider
// multiples (48, 96, 128) and widths the SIMD kernels do not take (12, 5: the generic fallback).
const std::vector<std::pair<int64_t, int64_t>> kWidths = {{8, 8},
                                                          {16, 16},
                                                          {32, 32},
                                                          {64, 64},
                                                          {16, 32},
                                                          {40, 8},
                                                          {32, 48},
                                                          {24, 96},
                                                          {7, 128},
                                                          {16, 12},
                                                          {3, 5}};

TEST(FusedConv, SubmanifoldEqualsTheGemmPathAtEveryWidthOnEveryVariant) {
  ForEachIsa([&](const std::string& isa) {
    for (const auto& [cin, cout] : kWidths) {
      const SparseTensor x = RandomSites({24, 24, 10}, 2, 0.12, cin, 100 + cin);
      const Rulebook& rb = x.cache->Submanifold(x, {3, 3, 3});
      const torch::Tensor w = torch::randn({27, cin, cout}) * 0.2;
      const torch::Tensor probe = torch::randn({x.rows(), cout});
      ExpectSame(Apply(x.features, w, probe, rb, ConvBackend::kCpuFused),
                 Apply(x.features, w, probe, rb, ConvBackend::kCpuGemm),
                 isa + " " + std::to_string(cin) + "->" + std::to_string(cout));
    }
  });
}

TEST(FusedConv, StridedAndInverseEqualTheGemmPathOnEveryVariant) {
  ForEachIsa([&](const std::string& isa) {
    for (const auto& [cin, cout] : kWidths) {
      const SparseTensor fine = RandomSites({25, 23, 9}, 2, 0.15, cin, 200 + cin);
      const auto& down = fine.cache->Strided(fine, {2, 2, 2});
      const torch::Tensor w = torch::randn({8, cin, cout}) * 0.3;
      const torch::Tensor probe = torch::randn({down.rulebook.num_out, cout});
      const std::string what = isa + " " + std::to_string(cin) + "->" + std::to_string(cout);
      ExpectSame(Apply(fine.features, w, probe, down.rulebook, ConvBackend::kCpuFused),
                 Apply(fine.features, w, probe, down.rulebook, ConvBackend::kCpuGemm),
                 what + " strided");
      const SparseTensor coarse{torch::randn({down.rulebook.num_out, cin}),
                                down.coords,
                                down.spatial_shape,
                                2,
                                fine.cache};
      const Rulebook& inverse = fine.cache->Inverse(coarse, fine, {2, 2, 2});
      const torch::Tensor probe_fine = torch::randn({fine.rows(), cout});
      ExpectSame(Apply(coarse.features, w, probe_fine, inverse, ConvBackend::kCpuFused),
                 Apply(coarse.features, w, probe_fine, inverse, ConvBackend::kCpuGemm),
                 what + " inverse");
    }
  });
}

TEST(FusedConv, EqualsTheGemmPathOnTheSitesOfARealScan) {
  const SparseTensor x = KittiSites(32);
  if (!x.coords.defined()) GTEST_SKIP() << teflow_tests::KittiSequenceMissing();
  ASSERT_GT(x.rows(), 5000);
  const Rulebook& rb = x.cache->Submanifold(x, {3, 3, 3});
  const auto& down = x.cache->Strided(x, {2, 2, 2});
  ForEachIsa([&](const std::string& isa) {
    for (int64_t cout : {16, 32}) {
      const torch::Tensor w = torch::randn({27, 32, cout}) * 0.1;
      const torch::Tensor probe = torch::randn({x.rows(), cout});
      ExpectSame(Apply(x.features, w, probe, rb, ConvBackend::kCpuFused),
                 Apply(x.features, w, probe, rb, ConvBackend::kCpuGemm),
                 isa + " KITTI submanifold 32->" + std::to_string(cout));
      const torch::Tensor wd = torch::randn({8, 32, cout}) * 0.1;
      const torch::Tensor probe_down = torch::randn({down.rulebook.num_out, cout});
      ExpectSame(Apply(x.features, wd, probe_down, down.rulebook, ConvBackend::kCpuFused),
                 Apply(x.features, wd, probe_down, down.rulebook, ConvBackend::kCpuGemm),
                 isa + " KITTI strided 32->" + std::to_string(cout));
    }
  });
}

TEST(FusedConv, OnlyTheWeightOrOnlyTheFeaturesNeedAGradient) {
  const SparseTensor x = RandomSites({16, 16, 8}, 1, 0.2, 16, 7);
  const Rulebook& rb = x.cache->Submanifold(x, {3, 3, 3});
  const torch::Tensor w0 = torch::randn({27, 16, 16}) * 0.2;
  const Result both = Apply(x.features, w0, torch::ones({x.rows(), 16}), rb, ConvBackend::kCpuGemm);
  torch::Tensor w = w0.clone().requires_grad_(true);
  teflow::sparse::ApplyRulebook(x.features, w, rb, ConvBackend::kCpuFused).sum().backward();
  EXPECT_LT(RelativeError(w.grad(), both.dw), 1e-5);
  torch::Tensor f = x.features.clone().requires_grad_(true);
  teflow::sparse::ApplyRulebook(f, w0, rb, ConvBackend::kCpuFused).sum().backward();
  EXPECT_LT(RelativeError(f.grad(), both.dx), 1e-5);
  // Inference keeps no plan of the transposed pairs and still gives the same values.
  torch::NoGradGuard no_grad;
  EXPECT_LT(RelativeError(teflow::sparse::ApplyRulebook(x.features, w0, rb, ConvBackend::kCpuFused),
                          both.out),
            1e-5);
}

TEST(FusedConv, EmptyInputsAndSitesWithoutPairsGiveZeros) {
  const SparseTensor none =
      SparseTensor::Create(torch::zeros({0, 8}), torch::zeros({0, 4}, torch::kInt32), {4, 4, 4}, 1);
  const Rulebook& rb = none.cache->Submanifold(none, {3, 3, 3});
  EXPECT_EQ(teflow::sparse::ApplyRulebook(none.features, torch::randn({27, 8, 8}), rb).size(0), 0);
  // A strided convolution drops the last slice of an odd extent: its inverse gives those sites 0.
  const SparseTensor fine = RandomSites({5, 5, 5}, 1, 0.6, 8, 9);
  const auto& down = fine.cache->Strided(fine, {2, 2, 2});
  const SparseTensor coarse{
      torch::randn({down.rulebook.num_out, 8}), down.coords, down.spatial_shape, 1, fine.cache};
  const torch::Tensor up = teflow::sparse::ApplyRulebook(
      coarse.features, torch::randn({8, 8, 16}), fine.cache->Inverse(coarse, fine, {2, 2, 2}));
  const torch::Tensor dropped = (fine.coords.select(1, 1) == 4) | (fine.coords.select(1, 2) == 4) |
                                (fine.coords.select(1, 3) == 4);
  ASSERT_GT(dropped.sum().item<int64_t>(), 0);
  EXPECT_EQ(up.index({dropped}).abs().sum().item<float>(), 0.0f);
  EXPECT_GT(up.index({~dropped}).abs().sum().item<float>(), 0.0f);
}

TEST(FusedConv, TheDefaultIsTheFusedPathAndIsProfiled) {
  EXPECT_EQ(teflow::sparse::CpuConvBackend(), ConvBackend::kCpuFused);
  const SparseTensor x = RandomSites({10, 10, 10}, 1, 0.2, 8, 11);
  const Rulebook& rb = x.cache->Submanifold(x, {3, 3, 3});
  teflow::sparse::ResetConvProfile();
  teflow::sparse::EnableConvProfile(true);
  teflow::sparse::ApplyRulebook(x.features, torch::randn({27, 8, 16}), rb);
  teflow::sparse::EnableConvProfile(false);
  const auto p = teflow::sparse::ConvProfileTotals();
  EXPECT_EQ(p.macs, teflow::sparse::RulebookMacs(rb, 8, 16));
  EXPECT_GT(p.fused_s, 0.0);
  EXPECT_EQ(p.gemm_s, 0.0);
  EXPECT_THROW(teflow::sparse::SetCpuConvBackend(ConvBackend::kAuto), teflow::ConfigError);
}

TEST(KernelIsa, GenericAlwaysRunsAndAVariantTheCpuLacksIsRefusedByName) {
  const auto isas = teflow::sparse::AvailableKernelIsas();
  ASSERT_FALSE(isas.empty());
  EXPECT_EQ(isas.front(), KernelIsa::kGeneric);
  for (KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kAvx512}) {
    if (std::find(isas.begin(), isas.end(), isa) != isas.end()) continue;
    try {
      teflow::sparse::ForceKernelIsa(isa);
      FAIL() << "expected an error for " << teflow::sparse::KernelIsaName(isa);
    } catch (const teflow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("generic"), std::string::npos) << e.what();
    }
  }
  teflow::sparse::ForceKernelIsa(KernelIsa::kAuto);
  EXPECT_EQ(teflow::sparse::ActiveKernelIsa(), isas.back());
}

}  // namespace
