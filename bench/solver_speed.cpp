// Seconds per iteration and per frame pair of the optimisation baselines (solver/nsfp,
// solver/fastnsf, solver/icpflow) at several point counts.
//   solver_speed [--solver nsfp|fastnsf|icpflow|both|all] [--points 10000,30000,90000]
//                [--iterations N] [--threads N] [--full]
// Pair: frames 4 → 5 of scene 0 of the `av2` synthetic preset (seed 42069), ground KEPT, cropped
// to ±38.4 m × ±3 m, then N points of each frame drawn at random (with replacement and 1 cm
// jitter where N exceeds the frame). Each solver runs exactly --iterations steps (early stopping
// off) and the time per iteration is the total over the steps; the first pair is a warm-up.
// --full also runs the solver with its defaults (early stopping on) and prints the iterations it
// took and the seconds of that fit. ICP-Flow has no fixed-iteration mode: it always runs with its
// defaults (iterations = ICP iterations over its registered pairs), and on the pair with the
// ground REMOVED (it clusters non-ground points, as the reference does). "both" = nsfp, fastnsf.
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "teflow/api/solver.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/process_environment.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/run/session.hpp"

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

torch::Tensor Resample(const torch::Tensor& points, int64_t n) {
  const torch::Tensor rows = torch::randint(points.size(0), {n}, torch::kLong);
  torch::Tensor out = points.index_select(0, rows);
  if (n > points.size(0)) out = out + 0.01f * torch::randn_like(out);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  teflow::PrepareComputeEnvironment(argv);
  std::string which = "both", counts = "10000,30000,90000";
  int iterations = 10, threads = 2;
  bool full = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--full") {
      full = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--solver")
      which = v;
    else if (a == "--points")
      counts = v;
    else if (a == "--iterations")
      iterations = std::stoi(v);
    else if (a == "--threads")
      threads = std::stoi(v);
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (which != "nsfp" && which != "fastnsf" && which != "icpflow" && which != "both" &&
      which != "all") {
    std::fprintf(stderr, "--solver must be nsfp, fastnsf, icpflow, both or all\n");
    return 2;
  }
  at::set_num_threads(threads);
  teflow::LoadSessionPlugins({});
  const teflow::InMemoryScene scene(
      "bench", teflow::GenerateSynthScene(teflow::SynthPresetNamed("av2"), 42069, 0, 7));
  teflow::WindowOptions wo;
  wo.remove_ground(false).with_labels(false).range({-38.4, -38.4, -3.0, 38.4, 38.4, 3.0});
  const teflow::Window with_ground = teflow::BuildWindow(scene, 4, wo);
  wo.remove_ground(true);
  const teflow::Window without_ground = teflow::BuildWindow(scene, 4, wo);
  std::printf(
      "pair: %lld points at t, %lld at t+1 (ground kept; %lld and %lld without); %d threads; "
      "%d iterations per timing\n",
      static_cast<long long>(with_ground.points.size(0)),
      static_cast<long long>(with_ground.frames[0].points.size(0)),
      static_cast<long long>(without_ground.points.size(0)),
      static_cast<long long>(without_ground.frames[0].points.size(0)),
      threads,
      iterations);
  std::vector<int64_t> sizes;
  std::stringstream list(counts);
  for (std::string item; std::getline(list, item, ',');) sizes.push_back(std::stoll(item));
  std::vector<std::string> solvers{which};
  if (which == "both") solvers = {"nsfp", "fastnsf"};
  if (which == "all") solvers = {"nsfp", "fastnsf", "icpflow"};
  std::printf("%-8s %8s %14s %12s %16s\n",
              "solver",
              "points",
              "s/iteration",
              "full: iters",
              "full: s/pair");
  for (const std::string& name : solvers) {
    const bool registration = name == "icpflow";
    const auto defaults =
        teflow::Registry::Global().Create<teflow::Solver>(name, teflow::ParseYaml("{}", "bench"));
    const auto fixed = registration
                           ? defaults
                           : teflow::Registry::Global().Create<teflow::Solver>(
                                 name,
                                 teflow::ParseYaml("{iterations: " + std::to_string(iterations) +
                                                       ", early_patience: 0}",
                                                   "bench"));
    const teflow::Window& source = registration ? without_ground : with_ground;
    bool warm = false;
    for (int64_t n : sizes) {
      torch::manual_seed(static_cast<uint64_t>(n));
      teflow::Window w = source;
      w.points = Resample(source.points, n);
      w.frames[0].points = Resample(source.frames[0].points, n);
      if (registration) {
        if (!warm) defaults->Solve(w, {threads});
        warm = true;
        const auto t0 = std::chrono::steady_clock::now();
        const teflow::SolverResult f = defaults->Solve(w, {threads});
        std::printf("%-8s %8lld %14s %12lld %16.2f\n",
                    name.c_str(),
                    static_cast<long long>(n),
                    "-",
                    static_cast<long long>(f.iterations),
                    Seconds(t0));
        std::fflush(stdout);
        continue;
      }
      if (!warm) {
        fixed->Solve(w, {threads});
        warm = true;
      }
      auto t0 = std::chrono::steady_clock::now();
      const teflow::SolverResult r = fixed->Solve(w, {threads});
      const double per_iteration = Seconds(t0) / static_cast<double>(r.iterations);
      if (full) {
        t0 = std::chrono::steady_clock::now();
        const teflow::SolverResult f = defaults->Solve(w, {threads});
        std::printf("%-8s %8lld %14.4f %12lld %16.2f\n",
                    name.c_str(),
                    static_cast<long long>(n),
                    per_iteration,
                    static_cast<long long>(f.iterations),
                    Seconds(t0));
      } else {
        std::printf("%-8s %8lld %14.4f %12s %16s\n",
                    name.c_str(),
                    static_cast<long long>(n),
                    per_iteration,
                    "-",
                    "-");
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
