// Statistics of generated scenes, for `teflow synth` and for comparing with real data.
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "teflow/data/categories.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

SynthStats ComputeSynthStats(const std::vector<std::vector<Frame>>& scenes) {
  SynthStats s;
  s.classes = {"CAR", "OTHER_VEHICLES", "PEDESTRIAN", "WHEELED_VRU"};
  s.dynamic_fraction.assign(4, 0.0);
  std::vector<std::vector<double>> speeds(4);
  double points = 0, ground = 0, dynamic[4] = {0, 0, 0, 0};
  int64_t visible = 0, occluded = 0;
  for (const auto& frames : scenes) {
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const Frame& f = frames[k];
      ++s.frames;
      points += static_cast<double>(f.size());
      ground += f.ground_mask.sum().item<double>();
      const auto vis = f.extra.find("synth_visibility");
      if (vis != f.extra.end() && vis->second.size(0) > 0) {
        const torch::Tensor ratio = vis->second.select(1, 1).to(torch::kFloat64) /
                                    vis->second.select(1, 2).to(torch::kFloat64);
        visible += (vis->second.select(1, 1) > 0).sum().item<int64_t>();
        occluded += ((vis->second.select(1, 1) > 0) & (ratio < 0.6)).sum().item<int64_t>();
      }
      if (!f.flow.defined() || k + 1 >= frames.size()) continue;
      const torch::Tensor pose_flow = PoseFlow(f.points, f.pose, frames[k + 1].pose);
      const torch::Tensor residual = (f.flow - pose_flow).norm(2, 1);
      auto cat = f.flow_category.accessor<std::uint8_t, 1>();
      auto res = residual.accessor<float, 1>();
      for (int64_t i = 0; i < f.size(); ++i) {
        const int m = Av2MetaClass(cat[i]) - 1;  // the four foreground meta-classes
        if (m < 0 || res[i] <= 0.05f) continue;
        dynamic[m] += 1;
        speeds[static_cast<std::size_t>(m)].push_back(res[i] * 10.0);  // m/frame -> m/s at 10 Hz
      }
    }
  }
  s.points_per_frame = s.frames ? points / static_cast<double>(s.frames) : 0.0;
  s.ground_fraction = points > 0 ? ground / points : 0.0;
  for (int m = 0; m < 4; ++m) {
    s.dynamic_fraction[static_cast<std::size_t>(m)] = points > 0 ? dynamic[m] / points : 0.0;
    s.speed_percentiles.push_back({Percentile(speeds[static_cast<std::size_t>(m)], 0.1),
                                   Percentile(speeds[static_cast<std::size_t>(m)], 0.5),
                                   Percentile(speeds[static_cast<std::size_t>(m)], 0.9)});
  }
  s.partly_occluded_agents =
      visible > 0 ? static_cast<double>(occluded) / static_cast<double>(visible) : 0.0;
  return s;
}

std::string SynthStats::ToText() const {
  std::ostringstream out;
  char line[256];
  std::snprintf(
      line,
      sizeof line,
      "frames %lld, points per frame %.0f, ground %.1f %%, partly occluded agents %.1f %%\n",
      static_cast<long long>(frames),
      points_per_frame,
      100 * ground_fraction,
      100 * partly_occluded_agents);
  out << line;
  out << "  class            dynamic %   speed p10 / p50 / p90 (m/s)\n";
  for (std::size_t m = 0; m < classes.size(); ++m) {
    std::snprintf(line,
                  sizeof line,
                  "  %-16s %8.2f    %5.1f / %5.1f / %5.1f\n",
                  classes[m].c_str(),
                  100 * dynamic_fraction[m],
                  speed_percentiles[m][0],
                  speed_percentiles[m][1],
                  speed_percentiles[m][2]);
    out << line;
  }
  return out.str();
}

}  // namespace teflow
