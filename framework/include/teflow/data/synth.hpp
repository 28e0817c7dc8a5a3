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
// return). The last frame of a scene has no ground truth, as in OpenSceneFlow.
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
  double range_noise = 0.02;       ///< sigma of the range noise (m)
  double dropout = 0.05;           ///< probability that a return is lost
  double mixed_edge = 0.05;        ///< within this distance (m) of an agent's silhouette edge ...
  double mixed_probability = 0.5;  ///< ... a return mixes with the background behind it
  double pose_noise_xy = 0.0;      ///< sigma (m) of noise on the stored poses (not the GT)
  double pose_noise_yaw_deg = 0.0;
  int cars = 10, trucks = 2, buses = 1, articulated = 1, pedestrians = 10, cyclists = 3;
  int parked = 8;
  double street_length = 160.0;  ///< metres of road laid out ahead of and behind the ego start
};

/// The presets: "av2" (two stacked 32-beam lidars, 1800 columns), "nuscenes" (one 32-beam lidar,
/// 1080 columns), "cpu" (one 32-beam lidar, 900 columns, fewer agents), "smoke" (16 beams, 360
/// columns, a handful of agents). Throws ConfigError listing the names for an unknown one.
TEFLOW_API SynthPreset SynthPresetNamed(const std::string& name);
TEFLOW_API std::vector<std::string> SynthPresetNames();

/// Generate `frames` frames of scene number `scene_index` of the world seeded with `seed`.
/// Frame keys are 10 Hz timestamps in nanoseconds; the scene name is
/// "synth-<preset>-<seed>-<index>".
TEFLOW_API std::vector<Frame> GenerateSynthScene(const SynthPreset& preset,
                                                 std::uint64_t seed,
                                                 int scene_index,
                                                 int frames);

/// Statistics of generated frames (what `teflow synth` prints).
struct TEFLOW_API SynthStats {
  int64_t frames = 0;
  double points_per_frame = 0.0;
  double ground_fraction = 0.0;
  /// Per meta-class (CAR, OTHER_VEHICLES, PEDESTRIAN, WHEELED_VRU): fraction of all points that
  /// belong to a moving (> 0.05 m/frame residual) agent of that class, and speed percentiles (m/s)
  /// p10/p50/p90 of those points.
  std::vector<std::string> classes;
  std::vector<double> dynamic_fraction;
  std::vector<std::vector<double>> speed_percentiles;
  double partly_occluded_agents = 0.0;  ///< fraction of visible agents with < 60 % of their rays
  std::string ToText() const;
};

TEFLOW_API SynthStats ComputeSynthStats(const std::vector<std::vector<Frame>>& scenes);

}  // namespace teflow
