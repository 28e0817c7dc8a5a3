// The TeFlow loss per window, forward and backward, nearest-neighbour searches included: a
// synthetic scene (`cpu` preset, and `av2` for a window of about 30k points) labelled by the project's own chain (DUFOMap + HDBSCAN), window of
// target frame 4 with 3 history frames (5 frames, the paper's setting), ground removed, ±38.4 m.
// Target (issue 7): ≤ 30 ms per window (the reference Python needs about 325 ms on this machine
// class with a CPU k-d tree).
// Run: build/bin/bench_losses --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <map>
#include <string>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/session.hpp"

namespace {

teflow::Batch LabelledWindow(const std::string& preset) {
  static std::map<std::string, teflow::Batch> cache;
  if (cache.count(preset)) return cache.at(preset);
  const teflow::Batch batch = [&] {
    std::vector<teflow::Frame> frames = teflow::GenerateSynthScene(teflow::SynthPresetNamed(preset), 42069, 0, 8);
    const std::vector<teflow::PluginRef> chain = {teflow::PluginRef().name("dufomap"), teflow::PluginRef().name("hdbscan")};
    teflow::AttachLabels(frames, teflow::LabelScene(teflow::InMemoryScene("bench", frames), chain, 0));
    teflow::InMemoryScene scene("bench", frames);
    teflow::WindowOptions options;
    options.history(3).range({-38.4, -38.4, -3.0, 38.4, 38.4, 3.0});
    teflow::Batch b;
    b.windows.push_back(teflow::BuildWindow(scene, 4, options));
    return b;
  }();
  cache[preset] = batch;
  return batch;
}

void TeflowLossForwardBackward(benchmark::State& state) {
  const teflow::Batch batch = LabelledWindow(state.range(0) == 0 ? "cpu" : "av2");
  static const char* kOptions[] = {"{}", "{weights: {dynamic_cluster: 0, dynamic_chamfer: 0, static_flow: 0}}",
                                   "{weights: {chamfer: 0, dynamic_cluster: 0, static_flow: 0}}",
                                   "{weights: {chamfer: 0, dynamic_chamfer: 0, static_flow: 0}}",
                                   "{pool_frames: adjacent, chamfer_frames: adjacent}"};
  auto loss = teflow::Registry::Global().Create<teflow::Supervisor>("teflow", teflow::ParseYaml(kOptions[state.range(1)], "bench"));
  state.SetLabel(kOptions[state.range(1)]);
  const torch::Tensor init = torch::randn({batch.windows[0].points.size(0), 3}) * 0.05;
  for (auto _ : state) {
    torch::Tensor flow = init.clone().requires_grad_(true);
    teflow::TotalLoss(loss->Compute(batch, {flow})).backward();
    benchmark::DoNotOptimize(flow.grad().data_ptr());
  }
  const teflow::Window& w = batch.windows[0];
  state.counters["points"] = static_cast<double>(w.points.size(0));
  state.counters["dynamic"] = static_cast<double>((w.dynamic & (w.cluster > 0)).sum().item<int64_t>());
  state.counters["clusters"] = static_cast<double>(w.cluster.max().item<int64_t>());
  state.counters["frames"] = static_cast<double>(w.frames.size() + 1);
}
// Second argument: 0 = the whole loss; 1 = chamfer only; 2 = dynamic chamfer only; 3 = dynamic
// cluster loss only; 4 = the shipped code's frames (t−1 and t+1 only).
BENCHMARK(TeflowLossForwardBackward)->ArgNames({"av2", "terms"})->Args({0, 0})->Args({1, 0})->Args({1, 1})->Args({1, 2})
    ->Args({1, 3})->Args({1, 4})->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  teflow::LoadSessionPlugins({});
  at::set_num_threads(2);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
