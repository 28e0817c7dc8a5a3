// Sensor and world presets of the synthetic world.
#include "teflow/core/error.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/synth.hpp"

namespace teflow {
namespace {

std::vector<double> Linspace(double from, double to, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(n == 1 ? from : from + (to - from) * i / (n - 1));
  return v;
}

}  // namespace

std::vector<std::string> SynthPresetNames() { return {"av2", "nuscenes", "cpu", "smoke"}; }

SynthPreset SynthPresetNamed(const std::string& name) {
  SynthPreset p;
  p.name = name;
  if (name == "av2") {
    // Two stacked 32-beam lidars (AV2's VLP-32C pair): the upper one looks up to +15°, the lower
    // one mostly down; 10 Hz, 1800 columns each.
    SynthLidar up, down;
    up.elevations_deg = Linspace(-25.0, 15.0, 32);
    up.azimuth_steps = 1800;
    up.mount_z = 1.64;
    down.elevations_deg = Linspace(-25.0, 2.0, 32);
    down.azimuth_steps = 1800;
    down.mount_z = 1.53;
    down.lidar_id = 2;
    p.lidars = {up, down};
    p.max_range = 100.0;
    p.cars = 14, p.trucks = 3, p.buses = 2, p.articulated = 1, p.pedestrians = 16, p.cyclists = 4,
    p.parked = 12;
  } else if (name == "nuscenes") {
    SynthLidar l;  // HDL-32E: +10.67° to -30.67°
    l.elevations_deg = Linspace(-30.67, 10.67, 32);
    l.azimuth_steps = 1080;
    l.mount_x = 0.94;
    l.mount_z = 1.84;
    p.lidars = {l};
    p.max_range = 70.0;
    p.range_noise = 0.03;
    p.cars = 12, p.trucks = 2, p.buses = 1, p.articulated = 1, p.pedestrians = 14, p.cyclists = 3,
    p.parked = 10;
  } else if (name == "cpu") {
    SynthLidar l;
    l.elevations_deg = Linspace(-25.0, 12.0, 32);
    l.azimuth_steps = 900;
    p.lidars = {l};
    p.max_range = 60.0;
    p.cars = 8, p.trucks = 2, p.buses = 1, p.articulated = 1, p.pedestrians = 8, p.cyclists = 2,
    p.parked = 6;
  } else if (name == "smoke") {
    SynthLidar l;
    l.elevations_deg = Linspace(-22.0, 8.0, 16);
    l.azimuth_steps = 360;
    p.lidars = {l};
    p.max_range = 40.0;
    p.cars = 3, p.trucks = 1, p.buses = 0, p.articulated = 1, p.pedestrians = 3, p.cyclists = 1,
    p.parked = 2;
  } else {
    throw ConfigError("synthetic preset '" + name + "' does not exist" +
                      DidYouMean(name, SynthPresetNames()) +
                      "; presets: " + JoinNames(SynthPresetNames()));
  }
  return p;
}

}  // namespace teflow
