// Forward and forward+backward time and peak memory of a backbone on one window, and where the
// sparse convolutions' time goes.
//   backbone_speed [--backbone deltaflow|flow4d] [--config cpu|paper] [--repeats N] [--threads N]
//                  [--keep-ground]
// Window: target frame 4 (3 past frames, 5 frames as in the paper) of scene 0 of the `av2`
// synthetic preset (seed 42069), ground removed (kept with --keep-ground, about 60k points),
// cropped to the configuration's range. `cpu` and
// `paper` are the model options of experiments/base/profiles.yaml.
// Peak memory: the growth of the process's maximum resident set (getrusage) over the model's
// construction, after the inference passes and after the training passes.
#include <sys/resource.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/nn/conv_profile.hpp"
#include "teflow/run/session.hpp"
#include "timing.hpp"

namespace {

using teflow_bench::Median;
using teflow_bench::Seconds;

double PeakMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  std::string backbone = "deltaflow", config = "cpu";
  int repeats = 3, threads = 2;
  bool keep_ground = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--keep-ground") {
      keep_ground = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--backbone")
      backbone = v;
    else if (a == "--config")
      config = v;
    else if (a == "--repeats")
      repeats = std::stoi(v);
    else if (a == "--threads")
      threads = std::stoi(v);
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  at::set_num_threads(threads);
  teflow::LoadSessionPlugins({});
  std::string options;
  if (config == "cpu") {
    options = backbone == "deltaflow"
                  ? "{voxel_size: [0.3, 0.3, 0.3], planes: [8, 16, 32, 32, 32, 32, 32, 32, 16, 8]}"
                  : "{voxel_size: [0.3, 0.3, 0.3], point_cloud_range: [-38.4, -38.4, -3.0, 38.4, "
                    "38.4, 3.0], model_size: 8}";
  } else if (config == "paper") {
    options = "{}";
  } else {
    std::fprintf(stderr, "--config must be cpu or paper\n");
    return 2;
  }
  const teflow::InMemoryScene scene(
      "bench", teflow::GenerateSynthScene(teflow::SynthPresetNamed("av2"), 42069, 0, 6));
  teflow::WindowOptions wo;
  wo.history(3)
      .remove_ground(!keep_ground)
      .range(backbone == "flow4d" && config == "paper"
                 ? std::vector<double>{-51.2, -51.2, -3.2, 51.2, 51.2, 3.2}
                 : std::vector<double>{-38.4, -38.4, -3.0, 38.4, 38.4, 3.0});
  teflow::Batch batch;
  batch.windows.push_back(teflow::BuildWindow(scene, 4, wo));
  const double base = PeakMiB();
  auto model = teflow::Registry::Global().Create<teflow::Backbone>(
      backbone, teflow::ParseYaml(options, "bench"));
  int64_t params = 0;
  for (const auto& p : model->parameters()) params += p.numel();
  const double after_model = PeakMiB();
  std::printf(
      "backbone/%s, %s configuration %s: %lld parameters; window: %lld points at t, %zu other "
      "frames; %d threads\n",
      backbone.c_str(),
      config.c_str(),
      options.c_str(),
      static_cast<long long>(params),
      static_cast<long long>(batch.windows[0].points.size(0)),
      batch.windows[0].frames.size(),
      threads);

  std::vector<double> inference, forward, training;
  model->eval();
  {
    torch::NoGradGuard no_grad;
    model->Forward(batch);  // warm-up
    for (int r = 0; r < repeats; ++r) inference.push_back(Seconds([&] { model->Forward(batch); }));
  }
  const double after_inference = PeakMiB();
  model->train();
  for (int r = 0; r < repeats; ++r) forward.push_back(Seconds([&] { model->Forward(batch); }));
  for (int r = 0; r < repeats + 1; ++r) {
    const bool profile = r == repeats;  // the last pass is profiled, not timed
    teflow::sparse::ResetConvProfile();
    teflow::sparse::EnableConvProfile(profile);
    model->zero_grad();
    double total = Seconds([&] {
      const auto flow = model->Forward(batch);
      flow[0].pow(2).sum().backward();
    });
    teflow::sparse::EnableConvProfile(false);
    if (!profile) {
      training.push_back(total);
    } else {
      const auto p = teflow::sparse::ConvProfileTotals();
      const double conv = p.rulebook_s + p.gather_s + p.gemm_s + p.scatter_s;
      std::printf(
          "profiled forward+backward %.3f s; sparse convolutions %.3f s (%.0f%%): %s; everything "
          "else %.3f s\n",
          total,
          conv,
          100.0 * conv / total,
          p.ToText().c_str(),
          total - conv);
    }
  }
  const double after_training = PeakMiB();
  std::printf("inference (eval, no grad)  %8.1f ms   peak RSS growth %7.1f MiB\n",
              Median(inference) * 1e3,
              after_inference - after_model);
  std::printf("forward (train mode)       %8.1f ms\n", Median(forward) * 1e3);
  std::printf("forward + backward         %8.1f ms   peak RSS growth %7.1f MiB (model %0.1f MiB)\n",
              Median(training) * 1e3,
              after_training - after_model,
              after_model - base);
  return 0;
}
