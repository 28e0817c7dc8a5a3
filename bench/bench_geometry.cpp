// k-NN and chamfer throughput: two-direction 1-NN (two k-d tree builds + queries) and the truncated
// chamfer with its backward pass, on LiDAR-like clouds (two consecutive synthetic AV2-preset frames
// sub-sampled to N points). Target (issue 4): <= 50 ms for the 88k pair on 2 cores.
// Run: build/bin/bench_geometry --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <thread>

#include "teflow/data/synth.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/device_nearest.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/geometry/voxel.hpp"

namespace {

std::pair<torch::Tensor, torch::Tensor> Pair(int64_t n) {
  static const auto frames =
      teflow::GenerateSynthScene(teflow::SynthPresetNamed("av2"), 42069, 0, 2);
  torch::manual_seed(0);
  auto take = [n](const torch::Tensor& p) {
    return n < p.size(0) ? p.index_select(0, torch::randperm(p.size(0)).slice(0, 0, n)) : p;
  };
  return {take(frames[0].points), take(frames[1].points)};
}

void TwoWayNearest(benchmark::State& state) {
  const auto [a, b] = Pair(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
    benchmark::DoNotOptimize(teflow::NearestNeighbors(a, b, 1, threads).index.data_ptr());
    benchmark::DoNotOptimize(teflow::NearestNeighbors(b, a, 1, threads).index.data_ptr());
  }
  state.counters["points"] = static_cast<double>(a.size(0));
}
BENCHMARK(TwoWayNearest)
    ->Args({10000, 2})
    ->Args({30000, 2})
    ->Args({88000, 1})
    ->Args({88000, 2})
    ->Unit(benchmark::kMillisecond);

// The same two directions through LibTorch operations (teflow/geometry/device_nearest.hpp): the
// path CUDA tensors take, here on the CPU to compare with the trees.
void TwoWayNearestTorch(benchmark::State& state) {
  const auto [a, b] = Pair(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(teflow::TorchNearest(a, b, 1).index.data_ptr());
    benchmark::DoNotOptimize(teflow::TorchNearest(b, a, 1).index.data_ptr());
  }
  state.counters["points"] = static_cast<double>(a.size(0));
}
BENCHMARK(TwoWayNearestTorch)->Arg(10000)->Arg(30000)->Unit(benchmark::kMillisecond);

// Split of the two-way cost: one tree build and one batched query direction, per back end
// (0 = compact, 1 = FLANN) and leaf size (0 = the back end's default).
teflow::KnnBackend Backend(int64_t i) {
  return i == 0 ? teflow::KnnBackend::kCompact : teflow::KnnBackend::kFlann;
}

void TreeBuild(benchmark::State& state) {
  const auto [a, b] = Pair(88000);
  for (auto _ : state) {
    teflow::KdTree tree(b,
                        Backend(state.range(0)),
                        static_cast<int>(state.range(1)),
                        static_cast<int>(state.range(2)));
    benchmark::DoNotOptimize(tree.size());
  }
}
BENCHMARK(TreeBuild)
    ->ArgNames({"flann", "leaf", "threads"})
    ->Args({0, 0, 1})
    ->Args({0, 0, 2})
    ->Args({1, 0, 1})
    ->Unit(benchmark::kMillisecond);

void TreeQuery(benchmark::State& state) {
  const auto [a, b] = Pair(88000);
  const teflow::KdTree tree(b, Backend(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state)
    benchmark::DoNotOptimize(tree.Query(a, 1, static_cast<int>(state.range(2))).index.data_ptr());
}
BENCHMARK(TreeQuery)
    ->ArgNames({"flann", "leaf", "threads"})
    ->Args({0, 0, 1})
    ->Args({0, 0, 2})
    ->Args({0, 4, 1})
    ->Args({0, 16, 1})
    ->Args({0, 32, 1})
    ->Args({1, 0, 1})
    ->Args({1, 0, 2})
    ->Unit(benchmark::kMillisecond);

// The fixed cost of a batched query (conversion, Morton ordering, un-permuting): 88k queries
// against a one-point tree.
void QueryOverhead(benchmark::State& state) {
  const auto [a, b] = Pair(88000);
  const teflow::KdTree tree(b.slice(0, 0, 1));
  for (auto _ : state) benchmark::DoNotOptimize(tree.Query(a, 1, 2).index.data_ptr());
}
BENCHMARK(QueryOverhead)->Unit(benchmark::kMillisecond);

// Voxel hashing: one AV2-like frame into 0.2 m voxels, then the 27 neighbour lookups per voxel a
// 3x3x3 sparse convolution's rulebook needs.
void VoxelizeFrame(benchmark::State& state) {
  const auto [a, b] = Pair(88000);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        teflow::Voxelize(a, {0.2, 0.2, 0.2}, {-51.2, -51.2, -3.0}).coords.data_ptr());
  state.counters["voxels"] =
      static_cast<double>(teflow::Voxelize(a, {0.2, 0.2, 0.2}).coords.size(0));
}
BENCHMARK(VoxelizeFrame)->Unit(benchmark::kMillisecond);

void NeighbourLookups(benchmark::State& state) {
  const auto [a, b] = Pair(88000);
  const torch::Tensor coords = teflow::Voxelize(a, {0.2, 0.2, 0.2}).coords;
  std::vector<torch::Tensor> shifted;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        shifted.push_back(coords + torch::tensor({dx, dy, dz}, torch::kInt32));
  const torch::Tensor queries = torch::cat(shifted);
  for (auto _ : state) {
    const teflow::VoxelIndex index(coords);
    benchmark::DoNotOptimize(index.Lookup(queries).data_ptr());
  }
  state.counters["lookups"] = static_cast<double>(queries.size(0));
}
BENCHMARK(NeighbourLookups)->Unit(benchmark::kMillisecond);

void ChamferForwardBackward(benchmark::State& state) {
  auto [a, b] = Pair(state.range(0));
  for (auto _ : state) {
    torch::Tensor x = a.clone().requires_grad_(true);
    teflow::TruncatedChamfer(x, b, 4.0, 2).loss.backward();
    benchmark::DoNotOptimize(x.grad().data_ptr());
  }
}
BENCHMARK(ChamferForwardBackward)
    ->Arg(10000)
    ->Arg(30000)
    ->Arg(88000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  at::set_num_threads(2);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
