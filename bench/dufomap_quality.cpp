// dufomap_quality — DUFOMap's static accuracy (SA) and dynamic accuracy (DA), as the DUFOMap paper
// defines them, on synthetic scenes with ground truth, and its time per frame.
//
//   build/bin/dufomap_quality [--preset cpu] [--scenes 1] [--frames 40] [--seed 42069]
//                             [--set key=value ...]     (segmenter/dufomap options, e.g.
//                             resolution=0.1)
//
// SA = GT-static non-ground points labelled static / GT-static non-ground points; DA likewise for
// GT-dynamic points (‖flow − pose flow‖ ≥ 0.05 m/frame); every frame with a next frame. Also per
// range bin (3-D distance from the sensor), since void space is only observed where rays are
// dense. Ground points are forced static by the segmenter and are left out of both.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/run/session.hpp"

int main(int argc, char** argv) {
  std::string preset = "cpu", options_yaml;
  int scenes = 1, frames = 40;
  unsigned long long seed = 42069;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--preset")
      preset = value;
    else if (key == "--scenes")
      scenes = std::stoi(value);
    else if (key == "--frames")
      frames = std::stoi(value);
    else if (key == "--seed")
      seed = std::stoull(value);
    else if (key == "--set")
      options_yaml += (options_yaml.empty() ? "" : ", ") + value.substr(0, value.find('=')) + ": " +
                      value.substr(value.find('=') + 1);
    else {
      std::fprintf(stderr,
                   "unknown argument %s (see the header of bench/dufomap_quality.cpp)\n",
                   key.c_str());
      return 2;
    }
  }
  teflow::LoadSessionPlugins({});
  teflow::SetThreads(0);
  auto segmenter = teflow::Registry::Global().Create<teflow::Segmenter>(
      "dufomap", teflow::ParseYaml("{" + options_yaml + "}", "--set"));
  const std::vector<double> edges = {0, 10, 20, 35, 50, 1e9};
  const std::size_t bins = edges.size() - 1;
  std::vector<double> s_ok(bins), s_n(bins), d_ok(bins), d_n(bins);
  struct Instance {
    double points = 0, found = 0, speed = 0, range = 0, frames = 0;
    int category = 0;
  };
  std::map<int64_t, Instance> instances;  // GT-dynamic points by (scene, instance id)
  // GT-dynamic points split by their speed relative to the sensor (‖flow‖ in sensor coordinates):
  // an object that keeps pace with the ego never vacates space the sensor could see empty.
  double slow_ok = 0, slow_n = 0, fast_ok = 0, fast_n = 0;
  double seconds = 0;
  int64_t labelled_frames = 0, points = 0;
  for (int s = 0; s < scenes; ++s) {
    const std::vector<teflow::Frame> scene_frames =
        teflow::GenerateSynthScene(teflow::SynthPresetNamed(preset), seed, s, frames);
    teflow::InMemoryScene scene("synth", scene_frames);
    teflow::SceneLabels labels(static_cast<int64_t>(scene_frames.size()));
    const auto start = std::chrono::steady_clock::now();
    segmenter->Label(scene, labels, {});
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    labelled_frames += static_cast<int64_t>(scene_frames.size());
    for (std::size_t i = 0; i + 1 < scene_frames.size(); ++i) {
      const teflow::Frame& f = scene_frames[i];
      points += f.size();
      const torch::Tensor pose_flow = teflow::PoseFlow(f.points, f.pose, scene_frames[i + 1].pose);
      const torch::Tensor moving = (f.flow - pose_flow).norm(2, 1) >= 0.05;
      const torch::Tensor kept = ~f.ground_mask.to(torch::kBool);
      const torch::Tensor label = labels.At(static_cast<int64_t>(i), "dufo").to(torch::kBool);
      const torch::Tensor range = f.points.norm(2, 1);
      const torch::Tensor relative_fast = f.flow.norm(2, 1) * 10.0 >= 1.0;  // m/s at 10 Hz
      slow_ok += (kept & moving & ~relative_fast & label).sum().item<double>();
      slow_n += (kept & moving & ~relative_fast).sum().item<double>();
      fast_ok += (kept & moving & relative_fast & label).sum().item<double>();
      fast_n += (kept & moving & relative_fast).sum().item<double>();
      const torch::Tensor rows = (kept & moving).nonzero().squeeze(1);
      const torch::Tensor ids = f.instance_id.index_select(0, rows).to(torch::kInt64);
      const torch::Tensor found = label.index_select(0, rows).to(torch::kDouble);
      const torch::Tensor speed =
          (f.flow - pose_flow).index_select(0, rows).norm(2, 1).to(torch::kDouble) * 10.0;
      const torch::Tensor dist = range.index_select(0, rows).to(torch::kDouble);
      const torch::Tensor cat = f.flow_category.index_select(0, rows).to(torch::kInt64);
      for (int64_t r = 0; r < rows.size(0); ++r) {
        Instance& in = instances[s * 100000 + ids[r].item<int64_t>()];
        in.points += 1;
        in.found += found[r].item<double>();
        in.speed += speed[r].item<double>();
        in.range += dist[r].item<double>();
        in.category = static_cast<int>(cat[r].item<int64_t>());
      }
      for (std::size_t b = 0; b < bins; ++b) {
        const torch::Tensor in = kept & (range >= edges[b]) & (range < edges[b + 1]);
        s_ok[b] += (in & ~moving & ~label).sum().item<double>();
        s_n[b] += (in & ~moving).sum().item<double>();
        d_ok[b] += (in & moving & label).sum().item<double>();
        d_n[b] += (in & moving).sum().item<double>();
      }
    }
  }
  double so = 0, sn = 0, dok = 0, dn = 0;
  std::printf("preset %s, %d scene(s) x %d frames, options {%s}\n",
              preset.c_str(),
              scenes,
              frames,
              options_yaml.c_str());
  std::printf(
      "  %-10s %10s %10s %12s %12s\n", "range (m)", "SA %", "DA %", "static pts", "dynamic pts");
  for (std::size_t b = 0; b < bins; ++b) {
    so += s_ok[b], sn += s_n[b], dok += d_ok[b], dn += d_n[b];
    char range[32];
    std::snprintf(
        range, sizeof range, b + 1 == bins ? "%.0f+" : "%.0f-%.0f", edges[b], edges[b + 1]);
    std::printf("  %-10s %10.2f %10.2f %12.0f %12.0f\n",
                range,
                s_n[b] > 0 ? 100 * s_ok[b] / s_n[b] : 0.0,
                d_n[b] > 0 ? 100 * d_ok[b] / d_n[b] : 0.0,
                s_n[b],
                d_n[b]);
  }
  std::printf("  %-10s %10.2f %10.2f %12.0f %12.0f\n",
              "all",
              100 * so / sn,
              dn > 0 ? 100 * dok / dn : 0.0,
              sn,
              dn);
  std::printf(
      "  DA of GT-dynamic points moving >= 1 m/s relative to the sensor: %.2f %% (%.0f points); "
      "slower relative to the sensor (keeping pace with the ego): %.2f %% (%.0f points)\n",
      fast_n > 0 ? 100 * fast_ok / fast_n : 0.0,
      fast_n,
      slow_n > 0 ? 100 * slow_ok / slow_n : 0.0,
      slow_n);
  std::vector<std::pair<double, int64_t>> missed;
  for (const auto& [id, in] : instances) missed.push_back({in.points - in.found, id});
  std::sort(missed.rbegin(), missed.rend());
  std::printf(
      "  most-missed moving objects (scene*100000 + instance id):\n  %-10s %8s %9s %9s %9s %8s\n",
      "object",
      "category",
      "points",
      "speed m/s",
      "range m",
      "DA %");
  for (std::size_t k = 0; k < std::min<std::size_t>(8, missed.size()); ++k) {
    const Instance& in = instances[missed[k].second];
    std::printf("  %-10lld %8d %9.0f %9.2f %9.1f %8.1f\n",
                static_cast<long long>(missed[k].second),
                in.category,
                in.points,
                in.speed / in.points,
                in.range / in.points,
                100 * in.found / in.points);
  }
  std::printf(
      "  labelling: %.1f ms per frame (%.0f points per frame), integration and segmentation\n",
      1000 * seconds / static_cast<double>(labelled_frames),
      static_cast<double>(points) / static_cast<double>(labelled_frames - scenes));
  return 0;
}
