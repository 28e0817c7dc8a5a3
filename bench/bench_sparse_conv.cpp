// Sparse convolution speed on a LiDAR-shaped active set, against dense GEMM on this machine.
// Sites: frame t of an `av2`-preset synthetic window (ground removed, ±38.4 m × [−3, 3] m),
// voxelized like the paper's DeltaFlow (0.15 m, grid 512 × 512 × 40). Features random.
// Useful GFLOP/s = 2 · Σ_r pairs_r · C_in · C_out per application / time (empty kernel slots are
// never multiplied, so this is the work a dense-per-site method would also have to do).
// Paths: 0 = the fused CPU kernel (isa 0: the best this CPU has; 1 generic, 2 AVX2, 3 AVX-512,
// forced), 1 = the per-offset gather–GEMM–scatter path, 2 = LibTorch ops.
// Run: build/bin/bench_sparse_conv --benchmark_repetitions=3
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "teflow/core/process_environment.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/geometry/voxel.hpp"
#include "teflow/nn/conv_profile.hpp"
#include "teflow/nn/kernel_isa.hpp"
#include "teflow/nn/sparse_conv.hpp"

namespace {

using teflow::sparse::SparseTensor;

const SparseTensor& Sites() {
  static const SparseTensor sites = [] {
    const teflow::InMemoryScene scene(
        "bench", teflow::GenerateSynthScene(teflow::SynthPresetNamed("av2"), 42069, 0, 3));
    teflow::WindowOptions options;
    options.range({-38.4, -38.4, -3.0, 38.4, 38.4, 3.0});
    const teflow::Window w = teflow::BuildWindow(scene, 1, options);
    const auto v = teflow::Voxelize(
        w.points, {0.15, 0.15, 0.15}, {-38.4, -38.4, -3.0}, std::array<int64_t, 3>{512, 512, 40});
    const int64_t n = v.coords.size(0);
    const torch::Tensor coords = torch::cat({torch::zeros({n, 1}, torch::kInt32), v.coords}, 1);
    return SparseTensor::Create(torch::zeros({n, 1}), coords, {512, 512, 40}, 1);
  }();
  return sites;
}

void RulebookBuild(benchmark::State& state) {
  const SparseTensor& s = Sites();
  int64_t pairs = 0;
  for (auto _ : state)
    pairs = teflow::sparse::SubmanifoldRulebook(s.coords, s.spatial_shape, {3, 3, 3}).pairs();
  state.counters["sites"] = static_cast<double>(s.rows());
  state.counters["pairs"] = static_cast<double>(pairs);
}
BENCHMARK(RulebookBuild)->Unit(benchmark::kMillisecond);

void SubmConv(benchmark::State& state) {
  const SparseTensor& s = Sites();
  const int64_t c = state.range(0);
  const bool backward = state.range(1) != 0;
  const teflow::sparse::ConvBackend backends[] = {teflow::sparse::ConvBackend::kCpuFused,
                                                  teflow::sparse::ConvBackend::kCpuGemm,
                                                  teflow::sparse::ConvBackend::kTorchOps};
  const auto backend = backends[state.range(2)];
  const teflow::sparse::KernelIsa isas[] = {teflow::sparse::KernelIsa::kAuto,
                                            teflow::sparse::KernelIsa::kGeneric,
                                            teflow::sparse::KernelIsa::kAvx2,
                                            teflow::sparse::KernelIsa::kAvx512};
  try {
    teflow::sparse::ForceKernelIsa(isas[state.range(3)]);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  state.SetLabel(std::string(teflow::sparse::ConvBackendName(backend)) +
                 (backend == teflow::sparse::ConvBackend::kCpuFused
                      ? " " + teflow::sparse::KernelIsaName(teflow::sparse::ActiveKernelIsa())
                      : ""));
  torch::manual_seed(0);
  const auto& rb = s.cache->Submanifold(s, {3, 3, 3});
  const torch::Tensor x = torch::randn({s.rows(), c}).requires_grad_(backward);
  const torch::Tensor w = (torch::randn({27, c, c}) * 0.05).requires_grad_(backward);
  teflow::sparse::ApplyRulebook(x.detach(), w.detach(), rb, backend);  // plans built outside
  teflow::sparse::ResetConvProfile();
  teflow::sparse::EnableConvProfile(true);
  for (auto _ : state) {
    torch::Tensor y = teflow::sparse::ApplyRulebook(x, w, rb, backend);
    if (backward) y.sum().backward();
    benchmark::DoNotOptimize(y.data_ptr());
  }
  teflow::sparse::EnableConvProfile(false);
  teflow::sparse::ForceKernelIsa(teflow::sparse::KernelIsa::kAuto);
  const auto p = teflow::sparse::ConvProfileTotals();
  const double it = static_cast<double>(state.iterations());
  state.counters["fused_ms"] = p.fused_s / it * 1e3;
  state.counters["gather_ms"] = p.gather_s / it * 1e3;
  state.counters["gemm_ms"] = p.gemm_s / it * 1e3;
  state.counters["scatter_ms"] = p.scatter_s / it * 1e3;
  const double macs =
      static_cast<double>(teflow::sparse::RulebookMacs(rb, c, c)) * (backward ? 3.0 : 1.0);
  state.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * macs * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pairs"] = static_cast<double>(rb.pairs());
}
BENCHMARK(SubmConv)
    ->ArgNames({"C", "backward", "path", "isa"})
    ->ArgsProduct({{8, 16, 32, 64}, {0, 1}, {0, 1}, {0}})
    ->ArgsProduct({{16, 32}, {0, 1}, {0}, {1, 2}})
    ->Args({128, 0, 0, 0})
    ->Args({128, 1, 0, 0})
    ->Args({128, 0, 1, 0})
    ->Args({128, 1, 1, 0})
    ->Args({256, 0, 0, 0})
    ->Args({256, 0, 1, 0})
    ->Args({32, 0, 2, 0})
    ->Args({64, 1, 2, 0})
    ->Unit(benchmark::kMillisecond);

// Dense float GEMM [rows, C] · [C, C] (the per-offset product shape) and 1024³.
void DenseGemm(benchmark::State& state) {
  const int64_t rows = state.range(0), c = state.range(1);
  const torch::Tensor a = torch::randn({rows, c}), b = torch::randn({c, c});
  torch::Tensor out = torch::empty({rows, c});
  for (auto _ : state) {
    torch::mm_out(out, a, b);
    benchmark::DoNotOptimize(out.data_ptr());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * static_cast<double>(rows * c * c) * 1e-9,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(DenseGemm)
    ->ArgNames({"rows", "C"})
    ->Args({2800, 32})
    ->Args({2800, 64})
    ->Args({2800, 128})
    ->Args({8192, 32})
    ->Args({8192, 64})
    ->Args({8192, 128})
    ->Args({8192, 256})
    ->Args({1024, 1024})
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  at::set_num_threads(2);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
