// Data-layer throughput: synthetic frames generated per second, h5 frames read per second, windows
// built per second. Run: build/bin/bench_data --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <filesystem>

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

}  // namespace

int main(int argc, char** argv) {
  at::set_num_threads(1);  // the generator and reader are single-threaded; keep LibTorch alike
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
