// teflow/data/synth.hpp — the built-in synthetic LiDAR world (DESIGN.md §5).
//
// A ray-cast LiDAR drives through a procedurally laid-out street — ground with a gentle slope,
// curbs, buildings, poles, trees, parked vehicles — among moving agents of AV2 classes (cars,
// trucks, buses, an articulated truck with trailer, pedestrians, cyclists) that go straight, turn,
// accelerate, brake and stop. Occlusion and sparsity come from the ray casting; the sensor adds
// range noise and dropout, and returns at object edges can mix foreground and background.
// Deterministic for a seed.
//
// Output frames follow the OpenSceneFlow layout (write them with WriteH5Scene): points in the
// sensor frame, pose = sensor -> world, exact ground truth — absolute flow t -> t+1 (the point's
// position at t+1 on its object, in the sensor frame of t+1, minus the point), flow_is_valid,
// AV2 category indices, instance ids, ground mask, eval mask (|x|, |y| <= 50 m and not ground) —
// plus "synth_hit" in Frame::extra (uint8: 0 ground, 1 static structure, 2 agent, 3 mixed edge
// return) and "synth_structure" (uint8: the kind of static structure hit, SynthStructureNames()).
// The last frame of a scene has no ground truth, as in OpenSceneFlow.
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/data/frame.hpp"

namespace teflow {

/// One spinning LiDAR of the rig.
struct TEFLOW_API SynthLidar {
  std::vector<double> elevations_deg;                    ///< one per beam
  int azimuth_steps = 1800;                              ///< columns per revolution
  double mount_x = 1.35, mount_y = 0.0, mount_z = 1.64;  ///< in the ego frame (m)
  int lidar_id = 1;
};

/// Everything that defines a generated world.
struct TEFLOW_API SynthPreset {
  std::string name;
  std::vector<SynthLidar> lidars;
  double min_range = 1.5, max_range = 80.0;
  double range_noise = 0.02;  ///< sigma of the range noise (m)
  double dropout = 0.05;      ///< probability that a return is lost
  /// Grazing returns are weak: a return whose |cos(incidence)| is below this is kept with the
  /// probability |cos| / grazing_cos (distant road and façades seen along the street thin out
  /// as in real sweeps; 0 = off).
  double grazing_cos = 0.1;
  /// Distant returns are weak too: beyond this range (m) a return is kept with the probability
  /// (falloff_range / range)², the inverse-square fall of a diffuse target's echo (0 = off).
  double falloff_range = 0.0;
  double mixed_edge = 0.05;        ///< within this distance (m) of an agent's silhouette edge ...
  double mixed_probability = 0.5;  ///< ... a return mixes with the background behind it
  double pose_noise_xy = 0.0;      ///< sigma (m) of noise on the stored poses (not the GT)
  double pose_noise_yaw_deg = 0.0;
  int cars = 10, pedestrians = 10;
  /// Expected numbers of cyclists and large vehicles per scene: the whole part is laid out, the
  /// fractional part is a chance of one more (they are rare in real traffic, and a large one
  /// beside the ego fills its view).
  double cyclists = 3, trucks = 2, buses = 1, articulated = 1;
  double parked_share = 0.7;     ///< probability that a curb slot holds a parked vehicle
  double stopped_share = 0.45;   ///< vehicles in the lanes that stand for the whole clip
  double slow_share = 0.15;      ///< ... that creep at 0.5-3 m/s
  double standing_share = 0.45;  ///< pedestrian groups that stand
  double street_length = 160.0;  ///< metres of road laid out ahead of and behind the ego start
};

/// The presets (synth_presets.cpp documents every number and its source): "av2" (Argoverse 2's
/// two stacked VLP-32C, one inverted, 1800 columns), "waymo" (a 64-beam top lidar, +2.4° to
/// -17.6°, 75 m), "nuscenes" (one HDL-32E, 1080 columns), "cpu" (AV2's beam pattern at half the
/// beams and half the columns: the same ground and dynamic shares at a quarter of the points),
/// "smoke" (16 beams, 360 columns, a handful of agents). Throws ConfigError listing the names for
/// an unknown one.
TEFLOW_API SynthPreset SynthPresetNamed(const std::string& name);
TEFLOW_API std::vector<std::string> SynthPresetNames();

/// Generate `frames` frames of scene number `scene_index` of the world seeded with `seed`.
/// Frame keys are 10 Hz timestamps in nanoseconds; the scene name is
/// "synth-<preset>-<seed>-<index>".
TEFLOW_API std::vector<Frame> GenerateSynthScene(const SynthPreset& preset,
                                                 std::uint64_t seed,
                                                 int scene_index,
                                                 int frames);

/// The kinds of static structure a synthetic return can hit, indexed by Frame::extra
/// "synth_structure" (uint8; 0 = none: ground, an agent or a mixed edge return): "none",
/// "building", "vegetation", "pole", "sign", "fence", "wall", "kerb".
TEFLOW_API const std::vector<std::string>& SynthStructureNames();

}  // namespace teflow
