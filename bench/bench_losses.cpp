// The TeFlow loss per window, forward and backward, nearest-neighbour searches included: a
// synthetic scene (`cpu` preset, and `av2` for a window of about 30k points) labelled by the
// project's own chain (DUFOMap + HDBSCAN), window of sample frame 4 with 3 history frames (5
// frames, the paper's setting), ground removed, ±38.4 m. Target (issue 7): ≤ 30 ms per window (the
// reference Python needs about 325 ms on this machine class with a CPU k-d tree). Run:
// build/bin/bench_losses --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <string>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/geometry/ball_query.hpp"
#include "teflow/geometry/chamfer.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/losses/instance_mask_terms.hpp"
#include "teflow/losses/temporal_ensembling.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/session.hpp"

namespace {

teflow::Batch LabelledWindow(const std::string& preset) {
  static std::map<std::string, teflow::Batch> cache;
  if (cache.count(preset)) return cache.at(preset);
  const teflow::Batch batch = [&] {
    std::vector<teflow::Frame> frames =
        teflow::GenerateSynthScene(teflow::SynthPresetNamed(preset), 42069, 0, 8);
    const std::vector<teflow::PluginRef> chain = {teflow::PluginRef().name("dufomap"),
                                                  teflow::PluginRef().name("hdbscan")};
    teflow::AttachLabels(frames,
                         teflow::LabelScene(teflow::InMemoryScene("bench", frames), chain, 0));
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
  static const char* kOptions[] = {
      "{}",
      "{weights: {dynamic_cluster: 0, dynamic_chamfer: 0, static_flow: 0}}",
      "{weights: {chamfer: 0, dynamic_cluster: 0, static_flow: 0}}",
      "{weights: {chamfer: 0, dynamic_chamfer: 0, static_flow: 0}}",
      "{pool_frames: adjacent, chamfer_frames: adjacent}"};
  auto loss = teflow::Registry::Global().Create<teflow::Supervisor>(
      "teflow", teflow::ParseYaml(kOptions[state.range(1)], "bench"));
  state.SetLabel(kOptions[state.range(1)]);
  const torch::Tensor init = torch::randn({batch.windows[0].points.size(0), 3}) * 0.05;
  for (auto _ : state) {
    torch::Tensor flow = init.clone().requires_grad_(true);
    teflow::TotalLoss(loss->Compute(batch, {flow})).backward();
    benchmark::DoNotOptimize(flow.grad().data_ptr());
  }
  const teflow::Window& w = batch.windows[0];
  state.counters["points"] = static_cast<double>(w.points.size(0));
  state.counters["dynamic"] =
      static_cast<double>((w.dynamic & (w.cluster > 0)).sum().item<int64_t>());
  state.counters["clusters"] = static_cast<double>(w.cluster.max().item<int64_t>());
  state.counters["frames"] = static_cast<double>(w.frames.size() + 1);
}
// Second argument: 0 = the whole loss; 1 = chamfer only; 2 = dynamic chamfer only; 3 = dynamic
// cluster loss only; 4 = the released code's frames (t−1 and t+1 only).
BENCHMARK(TeflowLossForwardBackward)
    ->ArgNames({"av2", "terms"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({1, 3})
    ->Args({1, 4})
    ->Unit(benchmark::kMillisecond);

// SemanticFlow's mask terms alone (teflow/losses/instance_mask_terms.hpp) on the cpu window:
// random softmax masks of K = 64 slots and a small random flow, forward and backward. Argument:
// 0 rigid, 1 smoothness, 2 mask focal, 3 background focal, 4 foreground consistency.
void InstanceMaskTermForwardBackward(benchmark::State& state) {
  const teflow::Batch batch = LabelledWindow("cpu");
  const teflow::Window& w = batch.windows[0];
  const int64_t n = w.points.size(0);
  torch::manual_seed(3);
  const torch::Tensor logits0 = torch::randn({n, 64}) * 2, init = torch::randn({n, 3}) * 0.05;
  const torch::Tensor labels = teflow::InstanceSlotLabels(w, 64);
  static const char* kNames[] = {"rigid", "smooth", "mask", "bf_mask", "fg_consistent"};
  state.SetLabel(kNames[state.range(0)]);
  for (auto _ : state) {
    torch::Tensor logits = logits0.clone().requires_grad_(true);
    torch::Tensor flow = init.clone().requires_grad_(true);
    const torch::Tensor m = torch::softmax(logits, 1);
    torch::Tensor value;
    switch (state.range(0)) {
      case 0:
        value = teflow::RigidMaskTerm(w.points, flow, m);
        break;
      case 1:
        value = teflow::MaskSmoothnessTerm(w.points, m);
        break;
      case 2:
        value = teflow::MaskFocalTerm(m, labels);
        break;
      case 3:
        value = teflow::BackgroundFocalTerm(m, labels);
        break;
      default:
        value = teflow::ForegroundConsistencyTerm(w.points, m);
        break;
    }
    (value + flow.sum() * 0).backward();
    benchmark::DoNotOptimize(logits.grad().data_ptr());
  }
  state.counters["points"] = static_cast<double>(n);
}
BENCHMARK(InstanceMaskTermForwardBackward)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

// The smoothness term's neighbour searches alone on the same window: 0 = the 32 nearest
// (teflow::NearestNeighbors), 1 = the ball query (first 64 within 2 m, teflow::BallQuery).
void SmoothnessNeighbourSearch(benchmark::State& state) {
  const teflow::Batch batch = LabelledWindow("cpu");
  const torch::Tensor p = batch.windows[0].points;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      benchmark::DoNotOptimize(teflow::NearestNeighbors(p, p, 32).index.data_ptr());
    } else {
      benchmark::DoNotOptimize(teflow::BallQuery(p, p, 2.0, 64).data_ptr());
    }
  }
  state.SetLabel(state.range(0) == 0 ? "knn 32" : "ball 2 m, 64");
}
BENCHMARK(SmoothnessNeighbourSearch)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

// One chamfer of the loss alone: frame t moved by o·f against frame t+o of the av2 window
// (argument: the frame's position in Window::frames, 0 = t+1, 1 = t−1, ...), forward + backward.
void WindowChamferForwardBackward(benchmark::State& state) {
  const teflow::Batch batch = LabelledWindow("av2");
  const teflow::Window& w = batch.windows[0];
  const teflow::WindowFrame& frame = w.frames.at(static_cast<std::size_t>(state.range(0)));
  const torch::Tensor init = torch::randn({w.points.size(0), 3}) * 0.05;
  for (auto _ : state) {
    torch::Tensor flow = init.clone().requires_grad_(true);
    teflow::TruncatedChamfer(w.points + static_cast<double>(frame.offset) * flow,
                             frame.points,
                             4.0 * std::abs(frame.offset))
        .loss.backward();
    benchmark::DoNotOptimize(flow.grad().data_ptr());
  }
  state.counters["offset"] = frame.offset;
  state.counters["target_points"] = static_cast<double>(frame.points.size(0));
}
BENCHMARK(WindowChamferForwardBackward)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// Candidate pooling and voting alone, as supervisor/teflow runs it (teflow::EnsembleClusterTargets,
// paper defaults, Top-K 5): 30 clusters of 400 points, the NN displacements towards 4 other frames
// given (t+1, t−1, t−2, t−3), the internal candidates as per-cluster means of the predicted flow,
// forward and backward. Argument 1: the one-cluster form called per cluster instead.
// Target (issue 7): ≤ 2 ms per window.
void PoolingAndVoting(benchmark::State& state) {
  torch::manual_seed(5);
  const int64_t clusters = 30, points = 400;
  teflow::ClusterEvidence evidence;
  for (int64_t c = 0; c <= clusters; ++c) evidence.start.push_back(c * points);
  const torch::Tensor velocity =
      (torch::randn({clusters, 1, 3}) * torch::tensor({1.0f, 1.0f, 0.05f}))
          .expand({clusters, points, 3})
          .reshape({-1, 3});
  const torch::Tensor predicted = velocity + torch::randn({clusters * points, 3}) * 0.1;
  for (int offset : {+1, -1, -2, -3}) {
    evidence.offsets.push_back(offset);
    evidence.displacement.push_back(velocity * static_cast<double>(offset) +
                                    torch::randn({clusters * points, 3}) * 0.2);
  }
  const torch::Tensor lengths = torch::full({clusters}, points, torch::kInt64);
  const teflow::EnsembleOptions options;
  const bool one_by_one = state.range(0) == 1;
  for (auto _ : state) {
    torch::Tensor flow = predicted.clone().requires_grad_(true);
    torch::Tensor targets;
    if (one_by_one) {
      std::vector<torch::Tensor> each;
      for (int64_t c = 0; c < clusters; ++c) {
        std::vector<teflow::FrameEvidence> e;
        for (std::size_t f = 0; f < evidence.offsets.size(); ++f) {
          e.push_back({evidence.offsets[f],
                       evidence.displacement[f].slice(0, c * points, (c + 1) * points)});
        }
        each.push_back(
            teflow::EnsembleClusterTarget(flow.slice(0, c * points, (c + 1) * points), e, options)
                .target);
      }
      targets = torch::stack(each);
    } else {
      const torch::Tensor means = at::segment_reduce(flow, "mean", lengths);
      targets = teflow::EnsembleClusterTargets(means, evidence, options).targets;
    }
    targets.sum().backward();
    benchmark::DoNotOptimize(flow.grad().data_ptr());
  }
  state.counters["clusters"] = static_cast<double>(clusters);
  state.SetLabel(one_by_one ? "one cluster per call" : "all clusters in one call");
}
BENCHMARK(PoolingAndVoting)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  teflow::LoadSessionPlugins({});
  at::set_num_threads(std::getenv("BENCH_THREADS") ? std::atoi(std::getenv("BENCH_THREADS")) : 2);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
