// HDBSCAN throughput (exact mode, OpenSceneFlow settings: min_cluster_size 20, ε 0.7, alpha 1) on
// KITTI-derived non-ground sets: frame 0 of the KITTI sequence (tests/kitti_sequence.hpp), points
// with z > −1.4 m and ‖xy‖ ≤ 35 m, random subsets of N. Target (issue 5): ≤ 100 ms for 10k points.
// Run: build/bin/bench_cluster --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <filesystem>

#include "kitti_sequence.hpp"
#include "teflow/cluster/hdbscan.hpp"
#include "teflow/data/kitti.hpp"

namespace {

torch::Tensor KittiNonGround(int64_t n) {
  static const torch::Tensor all = [] {
    const std::string folder = teflow_tests::KittiSequenceDir();
    if (!std::filesystem::exists(folder)) return torch::Tensor();
    const torch::Tensor p = teflow::KittiSequence(folder).Read(0).points.to(torch::kFloat64);
    const torch::Tensor keep = (p.select(1, 2) > -1.4) & (p.slice(1, 0, 2).norm(2, 1) <= 35.0);
    return p.index({keep});
  }();
  if (!all.defined()) return all;
  torch::manual_seed(7);
  return all.index_select(0, torch::randperm(all.size(0)).slice(0, 0, std::min(n, all.size(0))));
}

void HdbscanKitti(benchmark::State& state) {
  const torch::Tensor points = KittiNonGround(state.range(0));
  if (!points.defined()) {
    state.SkipWithError(teflow_tests::KittiSequenceMissing().c_str());
    return;
  }
  teflow::HdbscanOptions options;
  options.cluster_selection_epsilon(0.7).threads(static_cast<int64_t>(state.range(1)));
  int64_t clusters = 0;
  for (auto _ : state) clusters = teflow::Hdbscan(points, options).clusters;
  state.counters["points"] = static_cast<double>(points.size(0));
  state.counters["clusters"] = static_cast<double>(clusters);
}
BENCHMARK(HdbscanKitti)
    ->ArgNames({"n", "threads"})
    ->Args({5000, 2})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Args({20000, 2})
    ->Args({40000, 2})
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  at::set_num_threads(2);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
