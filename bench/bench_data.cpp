// Data-layer throughput: synthetic frames generated per second, h5 frames read per second, windows
// built per second, and the training step's jitter noise (180,000 clipped normal draws, about a
// batch-2 cpu window's points × 3) by the standard loop and by FillClippedNormal on each path.
// Run: build/bin/bench_data --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <vector>

#include "teflow/core/normal_noise.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"

namespace {

namespace fs = std::filesystem;

void GenerateFrames(benchmark::State& state, const char* preset) {
  const teflow::SynthPreset p = teflow::SynthPresetNamed(preset);
  int64_t frames = 0, points = 0;
  for (auto _ : state) {
    const auto scene = teflow::GenerateSynthScene(p, 42069, 0, 10);
    frames += 10;
    for (const auto& f : scene) points += f.size();
    benchmark::DoNotOptimize(scene.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["points/frame"] = static_cast<double>(points) / static_cast<double>(frames);
}
BENCHMARK_CAPTURE(GenerateFrames, smoke, "smoke")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GenerateFrames, cpu, "cpu")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GenerateFrames, av2, "av2")->Unit(benchmark::kMillisecond);

std::string SceneFile(const char* preset) {
  const fs::path path = fs::temp_directory_path() / (std::string("teflow_bench_") + preset + ".h5");
  if (!fs::exists(path))
    teflow::WriteH5Scene(path.string(),
                         teflow::GenerateSynthScene(teflow::SynthPresetNamed(preset), 1, 0, 10));
  return path.string();
}

void ReadFrames(benchmark::State& state, const char* preset) {
  const teflow::H5Scene scene(SceneFile(preset));
  int64_t frames = 0;
  for (auto _ : state) {
    for (int64_t i = 0; i < scene.size(); ++i)
      benchmark::DoNotOptimize(scene.Read(i).points.data_ptr());
    frames += scene.size();
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(ReadFrames, cpu, "cpu")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(ReadFrames, av2, "av2")->Unit(benchmark::kMillisecond);

void BuildWindows(benchmark::State& state) {
  const teflow::H5Scene scene(SceneFile("av2"));
  const auto options = teflow::WindowOptions().history(3).range({-38.4, -38.4, -3, 38.4, 38.4, 3});
  int64_t windows = 0;
  for (auto _ : state) {
    for (int64_t t = 3; t + 1 < scene.size(); ++t)
      benchmark::DoNotOptimize(teflow::BuildWindow(scene, t, options).points.data_ptr());
    windows += scene.size() - 4;
  }
  state.counters["windows/s"] =
      benchmark::Counter(static_cast<double>(windows), benchmark::Counter::kIsRate);
}
BENCHMARK(BuildWindows)->Unit(benchmark::kMillisecond);

constexpr std::int64_t kJitterDraws = 180000;

// The loop the augmentation ran before FillClippedNormal: one std::normal_distribution draw at a
// time.
void JitterNoiseStandard(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::vector<float> out(kJitterDraws);
  for (auto _ : state) {
    std::normal_distribution<double> normal(0.0, 0.01);
    for (float& v : out) v = static_cast<float>(std::clamp(normal(rng), -0.05, 0.05));
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(JitterNoiseStandard)->Unit(benchmark::kMillisecond);

// The same draws by FillClippedNormal; argument 1 forces the generic path, 0 the best the CPU has.
void JitterNoiseFill(benchmark::State& state) {
  teflow::ForceGenericRandomKernels(state.range(0) == 1);
  teflow::Mt19937_64 rng(1);
  std::vector<float> out(kJitterDraws);
  for (auto _ : state) {
    teflow::FillClippedNormal(rng, 0.01, 0.05, out.data(), kJitterDraws);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(teflow::RandomKernelsVectorized() ? "AVX-512" : "generic");
  teflow::ForceGenericRandomKernels(false);
}
BENCHMARK(JitterNoiseFill)->ArgName("generic")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  at::set_num_threads(1);  // the generator and reader are single-threaded; keep LibTorch alike
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
