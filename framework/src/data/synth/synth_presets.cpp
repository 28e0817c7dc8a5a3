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

// The VLP-32C's 32 beam elevations (degrees), dense around the horizon (Velodyne VLP-32C user
// manual, laser firing table). Argoverse 2's rig stacks two of them on the roof; the lower one is
// mounted upside down (the down_lidar rotation in a log's egovehicle_SE3_sensor.feather is ~180°
// about x), so its beams are these negated.
const std::vector<double>& Vlp32cElevations() {
  static const std::vector<double> e = {
      -25.0, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4.0,   -3.667, -3.333,
      -3.0,  -2.667,  -2.333, -2.0,   -1.667, -1.333, -1.0,   -0.667, -0.333, 0.0,    0.333,
      0.667, 1.0,     1.333,  1.667,  2.333,  3.333,  4.667,  7.0,    10.333, 15.0};
  return e;
}

// Every `step`-th elevation of `e`, negated when `inverted`.
std::vector<double> Beams(const std::vector<double>& e, int step, bool inverted, int first = 0) {
  std::vector<double> out;
  for (std::size_t i = static_cast<std::size_t>(first); i < e.size();
       i += static_cast<std::size_t>(step))
    out.push_back(inverted ? -e[i] : e[i]);
  return out;
}

// AV2's two lidars (mounts from the av2-api test log's egovehicle_SE3_sensor: up_lidar at
// (1.35, 0, 1.64) m, down_lidar at (1.35, 0, 1.53) m), `columns` per revolution, every `step`-th
// beam of each.
std::vector<SynthLidar> Av2Rig(int columns, int step) {
  SynthLidar up, down;
  up.elevations_deg = Beams(Vlp32cElevations(), step, false);
  up.azimuth_steps = columns;
  up.mount_z = 1.64;
  down.elevations_deg = Beams(Vlp32cElevations(), step, true, step > 1 ? 1 : 0);
  down.azimuth_steps = columns;
  down.mount_z = 1.53;
  down.lidar_id = 2;
  return {up, down};
}

}  // namespace

std::vector<std::string> SynthPresetNames() { return {"av2", "waymo", "nuscenes", "cpu", "smoke"}; }

const std::vector<std::string>& SynthStructureNames() {
  static const std::vector<std::string> names = {
      "none", "building", "vegetation", "pole", "sign", "fence", "wall", "kerb", "clutter"};
  return names;
}

// Traffic: the counts are agents laid out along the ~200 m of street (the ego sees those within
// its range); the shares of parked, stopped, slow and standing agents and the counts were chosen so
// that `teflow stats synth:av2` matches the real Argoverse 2 sweep of docs/data.md in ground
// share, non-ground points in the crop, their pooled dynamic share and the median range, and that
// the share of points on labelled objects comes near the Argoverse 2 val split's published class
// mix (docs/data.md): few curb slots are taken, and large vehicles and cyclists are rare.
// docs/data.md has the measured ratios.
// The sensor model thins weak returns: grazing ones (asphalt seen at low elevation, façades along
// the street) and distant ones beyond 40 m (the real sweep has 90 % of its non-ground points
// within 36 m).
SynthPreset SynthPresetNamed(const std::string& name) {
  SynthPreset p;
  p.name = name;
  // The measured street's traffic, for every preset but smoke (which overrides it).
  p.cars = 4, p.trucks = 0.2, p.buses = 0.08, p.articulated = 0.04, p.pedestrians = 9;
  p.cyclists = 0.3;
  p.parked_share = 0.3, p.stopped_share = 0.45, p.slow_share = 0.15, p.standing_share = 0.45;
  p.grazing_cos = 0.2, p.falloff_range = 40.0;
  if (name == "av2") {
    // Two VLP-32C at 10 Hz: 0.2° azimuth steps = 1800 columns each; range 200 m in the data
    // sheet, 100 m here (few returns lie beyond).
    p.lidars = Av2Rig(1800, 1);
    p.max_range = 100.0;
  } else if (name == "waymo") {
    // Waymo Open Dataset top lidar (Sun et al., CVPR 2020, Table 1): 64 beams, vertical field
    // of view +2.4° to -17.6°, range 75 m, 10 Hz; 2650 columns (the range image width). The real
    // beam inclinations are per-vehicle calibration values; they are spaced evenly here. Mounted
    // on the roof ~2.2 m above the ground (our estimate).
    SynthLidar l;
    l.elevations_deg = Linspace(-17.6, 2.4, 64);
    l.azimuth_steps = 2650;
    l.mount_x = 1.43;
    l.mount_z = 2.18;
    p.lidars = {l};
    p.max_range = 75.0;
  } else if (name == "nuscenes") {
    SynthLidar l;  // HDL-32E: +10.67° to -30.67°
    l.elevations_deg = Linspace(-30.67, 10.67, 32);
    l.azimuth_steps = 1080;
    l.mount_x = 0.94;
    l.mount_z = 1.84;
    p.lidars = {l};
    p.max_range = 70.0;
    p.range_noise = 0.03;
  } else if (name == "cpu") {
    // The AV2 rig at every other beam of each lidar and 900 columns: a quarter of the rays, the
    // same beam pattern, hence the same ground and dynamic shares (docs/data.md).
    p.lidars = Av2Rig(900, 2);
    p.max_range = 60.0;
  } else if (name == "smoke") {
    SynthLidar l;
    l.elevations_deg = Linspace(-22.0, 8.0, 16);
    l.azimuth_steps = 360;
    p.lidars = {l};
    p.max_range = 40.0;
    p.cars = 6, p.trucks = 1, p.buses = 0, p.articulated = 1, p.pedestrians = 6, p.cyclists = 2;
    // A test world: every agent moves and fewer curb slots are taken, so that a few small frames
    // hold enough motion for the tests (the other presets are the measured street).
    p.stopped_share = 0.0, p.slow_share = 0.0, p.standing_share = 0.0, p.parked_share = 0.3;
    p.grazing_cos = 0.1, p.falloff_range = 0.0;  // the test world's sensor, as before
  } else {
    throw ConfigError("synthetic preset '" + name + "' does not exist" +
                      DidYouMean(name, SynthPresetNames()) +
                      "; presets: " + JoinNames(SynthPresetNames()));
  }
  return p;
}

}  // namespace teflow
