// Sparse convolutions against dense LibTorch convolutions on the same data scattered into a grid:
// submanifold (3×3×3 and 1×1), strided 2×2×2 with odd extents (the dropped last slice), the paired
// inverse, and 4-D kernels (3,3,3,1) and (1,1,1,3) — forward values and gradients of features
// and weights, for every back end (fused CPU, CPU GEMM, LibTorch ops). Also the rulebook cache and
// input checks.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/nn/conv_profile.hpp"
#include "teflow/nn/sparse_conv.hpp"

namespace {

using teflow::sparse::ConvBackend;
using teflow::sparse::SparseTensor;

// Random distinct sites of a batch of grids (each site active with probability `density`).
SparseTensor RandomSites(const std::vector<int64_t>& shape,
                         int64_t batch,
                         double density,
                         int64_t channels,
                         torch::ScalarType dtype,
                         uint64_t seed) {
  torch::manual_seed(seed);
  std::vector<int64_t> full = {batch};
  full.insert(full.end(), shape.begin(), shape.end());
  const torch::Tensor mask = torch::rand(full) < density;
  const torch::Tensor coords = torch::nonzero(mask).to(torch::kInt32);
  const torch::Tensor features =
      torch::randn({coords.size(0), channels}, torch::TensorOptions().dtype(dtype));
  return SparseTensor::Create(features, coords, shape, batch);
}

// [B, C, spatial...] dense grid holding the features at their sites (differentiable).
torch::Tensor Densify(const torch::Tensor& features, const SparseTensor& sites) {
  int64_t volume = sites.batch_size;
  for (int64_t e : sites.spatial_shape) volume *= e;
  const torch::Tensor flat = torch::zeros({volume, features.size(1)}, features.options())
                                 .index_copy(0, sites.Keys(), features);
  std::vector<int64_t> view = {sites.batch_size};
  view.insert(view.end(), sites.spatial_shape.begin(), sites.spatial_shape.end());
  view.push_back(features.size(1));
  std::vector<int64_t> order = {0, static_cast<int64_t>(view.size()) - 1};
  for (int64_t a = 1; a + 1 < static_cast<int64_t>(view.size()); ++a) order.push_back(a);
  return flat.view(view).permute(order);
}

// Rows of a dense [B, C, spatial...] output at `sites` → [N, C].
torch::Tensor AtSites(const torch::Tensor& dense, const SparseTensor& sites) {
  const int64_t c = dense.size(1);
  std::vector<int64_t> order = {0};
  for (int64_t a = 2; a < dense.dim(); ++a) order.push_back(a);
  order.push_back(1);
  return dense.permute(order).reshape({-1, c}).index_select(0, sites.Keys());
}

// Our [K, C_in, C_out] weight as a dense conv3d weight [C_out, C_in, kx, ky, kz].
torch::Tensor DenseWeight(const torch::Tensor& w, const std::vector<int64_t>& k) {
  return w.view({k[0], k[1], k[2], w.size(1), w.size(2)}).permute({4, 3, 0, 1, 2});
}

struct Grads {
  torch::Tensor out, dx, dw;
};

// Runs `f(x, w)`, back-propagates Σ out ⊙ probe, returns out and the gradients.
template <class F>
Grads RunAndBackprop(const torch::Tensor& x0,
                     const torch::Tensor& w0,
                     const torch::Tensor& probe,
                     F f) {
  torch::Tensor x = x0.detach().clone().requires_grad_(true),
                w = w0.detach().clone().requires_grad_(true);
  torch::Tensor out = f(x, w);
  (out * probe).sum().backward();
  return {out.detach(), x.grad(), w.grad()};
}

void ExpectClose(const Grads& a, const Grads& b, double tol) {
  EXPECT_TRUE(torch::allclose(a.out, b.out, tol, tol))
      << (a.out - b.out).abs().max().item<double>();
  EXPECT_TRUE(torch::allclose(a.dx, b.dx, tol, tol)) << (a.dx - b.dx).abs().max().item<double>();
  EXPECT_TRUE(torch::allclose(a.dw, b.dw, tol, tol)) << (a.dw - b.dw).abs().max().item<double>();
}

class EveryBackend : public ::testing::TestWithParam<ConvBackend> {};

TEST_P(EveryBackend, SubmanifoldEqualsDenseConv3dAtActiveSites) {
  for (const std::vector<int64_t>& kernel :
       {std::vector<int64_t>{3, 3, 3}, std::vector<int64_t>{1, 1, 1}}) {
    SparseTensor x = RandomSites({7, 6, 5}, 2, 0.3, 4, torch::kFloat64, 1);
    teflow::sparse::SubMConv conv(4, 5, kernel, /*bias=*/true);
    conv->to(torch::kFloat64);
    conv->backend = GetParam();
    const torch::Tensor probe = torch::randn({x.rows(), 5}, torch::kFloat64);
    const Grads sparse = RunAndBackprop(
        x.features, conv->weight, probe, [&](const torch::Tensor& f, const torch::Tensor& w) {
          return teflow::sparse::ApplyRulebook(f, w, x.cache->Submanifold(x, kernel), GetParam()) +
                 conv->bias.detach();
        });
    const Grads dense = RunAndBackprop(
        x.features, conv->weight, probe, [&](const torch::Tensor& f, const torch::Tensor& w) {
          const torch::Tensor out = torch::conv3d(
              Densify(f, x), DenseWeight(w, kernel), conv->bias.detach(), 1, kernel[0] / 2);
          return AtSites(out, x);
        });
    ExpectClose(sparse, dense, 1e-10);
    // The module gives the same values.
    if (kernel[0] == 3) {
      EXPECT_TRUE(torch::allclose(
          conv->forward(x.Replace(x.features.detach())).features, sparse.out, 1e-10, 1e-10));
    }
  }
}

TEST_P(EveryBackend, StridedEqualsDenseConv3dWithTheOddSliceDropped) {
  SparseTensor x = RandomSites({7, 6, 5}, 2, 0.35, 3, torch::kFloat64, 2);
  const std::vector<int64_t> k = {2, 2, 2};
  const auto& down = x.cache->Strided(x, k);
  EXPECT_EQ(down.spatial_shape, (std::vector<int64_t>{3, 3, 2}));
  const SparseTensor coarse =
      SparseTensor{torch::Tensor(), down.coords, down.spatial_shape, 2, x.cache};
  torch::manual_seed(3);
  const torch::Tensor w = torch::randn({8, 3, 4}, torch::kFloat64);
  const torch::Tensor probe = torch::randn({coarse.rows(), 4}, torch::kFloat64);
  const Grads sparse =
      RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        return teflow::sparse::ApplyRulebook(f, ww, down.rulebook, GetParam());
      });
  torch::Tensor dense_out;
  const Grads dense =
      RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        dense_out = torch::conv3d(Densify(f, x), DenseWeight(ww, k), {}, 2);
        return AtSites(dense_out, coarse);
      });
  ExpectClose(sparse, dense, 1e-10);
  // Every coarse site with any input is in the output set: the dense output is zero elsewhere.
  const torch::Tensor rest = Densify(torch::ones({coarse.rows(), 4}, torch::kFloat64), coarse) == 0;
  EXPECT_EQ(dense_out.detach().masked_select(rest).abs().max().item<double>(), 0.0);
  // Sites in the last x slice (x = 6 of 7) and z slice (z = 4 of 5) reach no coarse site.
  const torch::Tensor c = x.coords;
  const torch::Tensor dropped = (c.select(1, 1) == 6) | (c.select(1, 3) == 4);
  EXPECT_GT(dropped.sum().item<int64_t>(), 0);
  EXPECT_EQ(down.rulebook.pairs(), x.rows() - dropped.sum().item<int64_t>());
}

TEST_P(EveryBackend, InverseEqualsDenseTransposedConvOnThePairedInputSet) {
  SparseTensor fine = RandomSites({7, 6, 5}, 1, 0.35, 1, torch::kFloat64, 4);
  const std::vector<int64_t> k = {2, 2, 2};
  teflow::sparse::SparseDownConv down(1, 3, k);
  down->to(torch::kFloat64);
  const SparseTensor coarse = down->forward(fine);
  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({coarse.rows(), 3}, torch::kFloat64);
  const torch::Tensor w = torch::randn({8, 3, 2}, torch::kFloat64);
  const torch::Tensor probe = torch::randn({fine.rows(), 2}, torch::kFloat64);
  const auto& rb = fine.cache->Inverse(coarse, fine, k);
  const Grads sparse =
      RunAndBackprop(x, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        return teflow::sparse::ApplyRulebook(f, ww, rb, GetParam());
      });
  const Grads dense =
      RunAndBackprop(x, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        const torch::Tensor wt =
            ww.view({2, 2, 2, 3, 2}).permute({3, 4, 0, 1, 2});  // [C_in, C_out, 2, 2, 2]
        torch::Tensor out =
            torch::conv_transpose3d(Densify(f, coarse), wt, {}, 2);  // [1, 2, 6, 6, 4]
        out = torch::constant_pad_nd(out, {0, 1, 0, 0, 0, 1});       // back to 7 × 6 × 5
        return AtSites(out, fine);
      });
  ExpectClose(sparse, dense, 1e-10);
  // Sites whose parent was dropped get exactly zero.
  const torch::Tensor dropped = (fine.coords.select(1, 1) == 6) | (fine.coords.select(1, 3) == 4);
  EXPECT_EQ(sparse.out.index({dropped}).abs().sum().item<double>(), 0.0);
}

TEST_P(EveryBackend, FourDimensionalKernelsEqualDenseConvolutionsPerAxis) {
  SparseTensor x = RandomSites({5, 4, 3, 4}, 1, 0.4, 2, torch::kFloat64, 6);
  torch::manual_seed(7);
  const torch::Tensor probe = torch::randn({x.rows(), 3}, torch::kFloat64);
  // (3,3,3,1): a 3-D convolution of every τ slice.
  {
    const std::vector<int64_t> k = {3, 3, 3, 1};
    const torch::Tensor w = torch::randn({27, 2, 3}, torch::kFloat64);
    const Grads sparse =
        RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
          return teflow::sparse::ApplyRulebook(f, ww, x.cache->Submanifold(x, k), GetParam());
        });
    const Grads dense =
        RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
          const torch::Tensor d = Densify(f, x);  // [1, C, X, Y, Z, T]
          const torch::Tensor slices = d.permute({0, 5, 1, 2, 3, 4}).reshape({4, 2, 5, 4, 3});
          const torch::Tensor out =
              torch::conv3d(slices, DenseWeight(ww, {3, 3, 3}), {}, 1, 1);  // [T, C', X, Y, Z]
          return AtSites(out.unsqueeze(0).permute({0, 2, 3, 4, 5, 1}), x);
        });
    ExpectClose(sparse, dense, 1e-10);
  }
  // (1,1,1,3): a 1-D convolution along τ, i.e. conv3d over (X·Y, Z, T) with a (1, 1, 3) kernel.
  {
    const std::vector<int64_t> k = {1, 1, 1, 3};
    const torch::Tensor w = torch::randn({3, 2, 3}, torch::kFloat64);
    const Grads sparse =
        RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
          return teflow::sparse::ApplyRulebook(f, ww, x.cache->Submanifold(x, k), GetParam());
        });
    const Grads dense =
        RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
          const torch::Tensor d = Densify(f, x).reshape({1, 2, 20, 3, 4});
          const torch::Tensor dw = ww.permute({2, 1, 0}).reshape({3, 2, 1, 1, 3});
          const torch::Tensor out = torch::conv3d(d, dw, {}, 1, torch::IntArrayRef({0, 0, 1}));
          return AtSites(out.reshape({1, 3, 5, 4, 3, 4}), x);
        });
    ExpectClose(sparse, dense, 1e-10);
  }
}

INSTANTIATE_TEST_SUITE_P(SparseConv,
                         EveryBackend,
                         ::testing::Values(ConvBackend::kCpuFused,
                                           ConvBackend::kCpuGemm,
                                           ConvBackend::kTorchOps),
                         [](const auto& test_info) {
                           return std::string(teflow::sparse::ConvBackendName(test_info.param));
                         });

TEST(SparseConv, BackendsAgreeInFloat32AtNetworkWidths) {
  SparseTensor x = RandomSites({40, 40, 12}, 2, 0.08, 32, torch::kFloat32, 8);
  torch::manual_seed(9);
  const torch::Tensor w = torch::randn({27, 32, 48}) * 0.05;
  const torch::Tensor probe = torch::randn({x.rows(), 48});
  const auto& rb = x.cache->Submanifold(x, {3, 3, 3});
  const Grads a =
      RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        return teflow::sparse::ApplyRulebook(f, ww, rb, ConvBackend::kCpuGemm);
      });
  const Grads b =
      RunAndBackprop(x.features, w, probe, [&](const torch::Tensor& f, const torch::Tensor& ww) {
        return teflow::sparse::ApplyRulebook(f, ww, rb, ConvBackend::kTorchOps);
      });
  ExpectClose(a, b, 1e-3);
  EXPECT_EQ(teflow::sparse::RulebookMacs(rb, 32, 48), rb.pairs() * 32 * 48);
}

TEST(SparseConv, RulebooksAreBuiltOncePerLevelAndKernel) {
  SparseTensor x = RandomSites({8, 8, 8}, 1, 0.3, 4, torch::kFloat32, 10);
  teflow::sparse::SubMConv a(4, 4, teflow::sparse::Kernel{3, 3, 3}),
      b(4, 4, teflow::sparse::Kernel{3, 3, 3});
  teflow::sparse::SparseDownConv down(4, 4, teflow::sparse::Kernel{2, 2, 2});
  teflow::sparse::SparseInverseConv up(4, 4, teflow::sparse::Kernel{2, 2, 2});
  SparseTensor y = b->forward(a->forward(x));
  EXPECT_EQ(x.cache->builds(), 1);
  const SparseTensor coarse = down->forward(y);
  a->forward(x);
  const SparseTensor back = up->forward(coarse, y);
  EXPECT_EQ(x.cache->builds(), 2);  // one submanifold, one strided; the inverse reuses the latter
  EXPECT_EQ(back.rows(), x.rows());
  EXPECT_TRUE(back.coords.equal(x.coords));
  // An inverse paired with the wrong level is refused.
  EXPECT_THROW(up->forward(y.Replace(torch::zeros({y.rows(), 4})), y), teflow::ShapeError);
}

// A level whose grid has more than 2^25 cells is looked up through the hash, a smaller one through
// the dense table: the same sites give the same pairs either way (half the offsets are searched
// and the other half mirrored in both).
TEST(SparseConv, DenseAndHashedSiteLookupsGiveTheSameRulebook) {
  const SparseTensor x = RandomSites({40, 40, 6}, 2, 0.15, 1, torch::kFloat32, 12);
  const auto dense = teflow::sparse::SubmanifoldRulebook(x.coords, {40, 40, 6}, {3, 3, 3});
  const auto hashed = teflow::sparse::SubmanifoldRulebook(x.coords, {4096, 4096, 6}, {3, 3, 3});
  EXPECT_EQ(dense.offset_start, hashed.offset_start);
  EXPECT_TRUE(dense.in_index.equal(hashed.in_index));
  EXPECT_TRUE(dense.out_index.equal(hashed.out_index));
  EXPECT_TRUE(dense.mirror_symmetric);
  // Mirror symmetry: offset 26 − r holds the pairs of offset r swapped.
  for (int64_t r = 0; r < 27; ++r) {
    const int64_t m = 26 - r;
    const auto pairs = [&](int64_t o, const torch::Tensor& a, const torch::Tensor& b) {
      const int64_t begin = dense.offset_start[o], n = dense.offset_start[o + 1] - begin;
      return std::get<0>(torch::sort(a.narrow(0, begin, n) * 100000 + b.narrow(0, begin, n)));
    };
    EXPECT_TRUE(
        pairs(r, dense.in_index, dense.out_index).equal(pairs(m, dense.out_index, dense.in_index)))
        << "offset " << r;
  }
}

TEST(SparseConv, BadSitesAreRefusedWithTheRow) {
  const torch::Tensor coords = torch::tensor({0, 1, 1, 1, 0, 9, 0, 0}, torch::kInt32).view({2, 4});
  try {
    SparseTensor::Create(torch::zeros({2, 1}), coords, {4, 4, 4}, 1);
    FAIL() << "expected a ShapeError";
  } catch (const teflow::ShapeError& e) {
    EXPECT_NE(std::string(e.what()).find("row 1 axis 0 coordinate 9"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(SparseTensor::Create(torch::zeros({2, 1}), coords.narrow(1, 0, 3), {4, 4, 4}, 1),
               teflow::ShapeError);
  EXPECT_THROW(teflow::sparse::SubmanifoldRulebook(coords, {4, 4, 4}, {2, 2, 2}),
               teflow::ShapeError);
}

}  // namespace

namespace {

TEST(ConvProfile, CountsTheUsefulWorkOnlyWhenEnabled) {
  SparseTensor x = RandomSites({10, 10, 10}, 1, 0.2, 8, torch::kFloat32, 11);
  const auto& rb = x.cache->Submanifold(x, {3, 3, 3});
  const torch::Tensor w = torch::randn({27, 8, 16});
  teflow::sparse::ResetConvProfile();
  teflow::sparse::ApplyRulebook(x.features, w, rb);
  EXPECT_EQ(teflow::sparse::ConvProfileTotals().macs, 0);
  teflow::sparse::EnableConvProfile(true);
  teflow::sparse::ApplyRulebook(x.features, w, rb);
  teflow::sparse::EnableConvProfile(false);
  const auto p = teflow::sparse::ConvProfileTotals();
  EXPECT_EQ(p.macs, teflow::sparse::RulebookMacs(rb, 8, 16));
  EXPECT_GT(p.fused_s, 0.0);
  EXPECT_NE(p.ToText().find("GFLOP/s"), std::string::npos);
}

}  // namespace
