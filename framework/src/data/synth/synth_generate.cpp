// Ray casts every frame of a synthetic scene and writes exact ground truth.
#include <torch/torch.h>

#include <cmath>
#include <random>

#include "synth_world.hpp"

namespace teflow {
namespace {

using synth::Hit;
using synth::Kind;
using synth::Object;
using synth::Pose2;
using synth::World;

constexpr double kGroundBand = 0.3;  // AV2 ground rule: z - h <= 0.3 m is ground

struct SensorPose {
  double x, y, z, yaw;
};

SensorPose SensorAt(const World& w, const SynthLidar& l, int k) {
  const Pose2& e = w.ego[static_cast<std::size_t>(k)];
  const double c = std::cos(e.yaw), s = std::sin(e.yaw);
  const double x = e.x + c * l.mount_x - s * l.mount_y, y = e.y + s * l.mount_x + c * l.mount_y;
  return {x, y, w.ground.Height(e.x, e.y) + l.mount_z, e.yaw};
}

torch::Tensor PoseMatrix(const SensorPose& s) {
  torch::Tensor m = torch::eye(4, torch::kFloat64);
  auto a = m.accessor<double, 2>();
  a[0][0] = std::cos(s.yaw);
  a[0][1] = -std::sin(s.yaw);
  a[1][0] = std::sin(s.yaw);
  a[1][1] = std::cos(s.yaw);
  a[0][3] = s.x;
  a[1][3] = s.y;
  a[2][3] = s.z;
  return m;
}

// World point -> sensor frame of `s`.
void ToSensor(const SensorPose& s, const double w[3], double out[3]) {
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const double dx = w[0] - s.x, dy = w[1] - s.y;
  out[0] = c * dx + sn * dy;
  out[1] = -sn * dx + c * dy;
  out[2] = w[2] - s.z;
}

// Where the world point `w` on object `o` is at frame k + 1 (rigid with the object).
void MoveWithObject(
    const Object& o, const synth::Ground& g, int k, const double w[3], double out[3]) {
  const Pose2& a = o.PoseAt(k);
  const Pose2& b = o.PoseAt(k + 1);
  const double za = g.Height(a.x, a.y), zb = g.Height(b.x, b.y);
  const double ca = std::cos(a.yaw), sa = std::sin(a.yaw);
  const double lx = ca * (w[0] - a.x) + sa * (w[1] - a.y),
               ly = -sa * (w[0] - a.x) + ca * (w[1] - a.y);
  const double cb = std::cos(b.yaw), sb = std::sin(b.yaw);
  out[0] = b.x + cb * lx - sb * ly;
  out[1] = b.y + sb * lx + cb * ly;
  out[2] = w[2] - za + zb;
}

}  // namespace

std::vector<Frame> GenerateSynthScene(const SynthPreset& preset,
                                      std::uint64_t seed,
                                      int scene_index,
                                      int frames) {
  std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(scene_index) * 7919ULL +
                      17ULL);
  const World world = synth::BuildWorld(preset, rng, frames);
  std::normal_distribution<double> noise(0.0, preset.range_noise);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> pose_xy(0.0, preset.pose_noise_xy);
  std::normal_distribution<double> pose_yaw(0.0, preset.pose_noise_yaw_deg * M_PI / 180.0);
  const std::string scene =
      "synth-" + preset.name + "-" + std::to_string(seed) + "-" + std::to_string(scene_index);
  const int n_objects = static_cast<int>(world.objects.size());

  std::vector<Frame> out;
  for (int k = 0; k < frames; ++k) {
    const bool has_next = k + 1 < frames;
    std::vector<float> pts, flow, dt;
    std::vector<std::uint8_t> category, hit_kind, lidar_id, structure;
    std::vector<std::int16_t> instance;
    std::vector<bool> ground;
    std::vector<std::int64_t> hits_nearest(static_cast<std::size_t>(n_objects), 0),
        hits_any(static_cast<std::size_t>(n_objects), 0);
    const SensorPose s0 = SensorAt(world, preset.lidars.front(), k);
    const SensorPose s1 = SensorAt(world, preset.lidars.front(), has_next ? k + 1 : k);

    for (const SynthLidar& lidar : preset.lidars) {
      const SensorPose s = SensorAt(world, lidar, k);
      const double origin[3] = {s.x, s.y, s.z};
      const int columns = lidar.azimuth_steps;
      const double phase = unit(rng) * 2 * M_PI / columns;
      // Broad phase: objects per azimuth column (sensor frame).
      std::vector<std::vector<int>> candidates(static_cast<std::size_t>(columns));
      for (int i = 0; i < n_objects; ++i) {
        const Object& o = world.objects[static_cast<std::size_t>(i)];
        const Pose2& p = o.PoseAt(k);
        const double dx = p.x - s.x, dy = p.y - s.y, dist = std::hypot(dx, dy);
        if (dist - o.radius > preset.max_range) continue;
        if (dist <= o.radius + 0.5) {
          for (auto& c : candidates) c.push_back(i);
          continue;
        }
        const double centre = std::atan2(dy, dx) - s.yaw;
        const double half = std::asin(std::min(1.0, (o.radius + 0.3) / dist));
        const int from =
            static_cast<int>(std::floor((centre - half - phase) / (2 * M_PI) * columns));
        const int to = static_cast<int>(std::ceil((centre + half - phase) / (2 * M_PI) * columns));
        for (int c = from; c <= to; ++c)
          candidates[static_cast<std::size_t>(((c % columns) + columns) % columns)].push_back(i);
      }
      for (double elevation_deg : lidar.elevations_deg) {
        const double e = elevation_deg * M_PI / 180.0;
        for (int col = 0; col < columns; ++col) {
          const double az = s.yaw + phase + 2 * M_PI * col / columns;
          const double d[3] = {std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e)};
          Hit hit;
          hit.t = preset.max_range;
          synth::IntersectGround(world.ground, origin, d, preset.min_range, preset.max_range, hit);
          for (int i : candidates[static_cast<std::size_t>(col)]) {
            const bool any = synth::IntersectObject(world.objects[static_cast<std::size_t>(i)],
                                                    k,
                                                    world.ground,
                                                    origin,
                                                    d,
                                                    preset.min_range,
                                                    preset.max_range,
                                                    i,
                                                    hit);
            if (any && world.objects[static_cast<std::size_t>(i)].kind == Kind::kAgent)
              ++hits_any[static_cast<std::size_t>(i)];
          }
          if (hit.t >= preset.max_range) continue;  // no return
          if (hit.object >= 0) ++hits_nearest[static_cast<std::size_t>(hit.object)];
          if (unit(rng) < preset.dropout) continue;
          if (hit.cos_incidence < preset.grazing_cos &&
              unit(rng) * preset.grazing_cos > hit.cos_incidence)
            continue;  // a grazing return too weak to register
          if (preset.falloff_range > 0 && hit.t > preset.falloff_range &&
              unit(rng) * hit.t * hit.t > preset.falloff_range * preset.falloff_range)
            continue;  // a distant return too weak to register
          double t = hit.t;
          int owner = hit.object;
          std::uint8_t kind =
              owner < 0
                  ? 0
                  : static_cast<std::uint8_t>(world.objects[static_cast<std::size_t>(owner)].kind);
          if (owner >= 0 && kind == 2 && hit.edge_distance < preset.mixed_edge &&
              unit(rng) < preset.mixed_probability) {
            // Mixed return: the beam footprint straddles the edge; range between fore- and
            // background.
            Hit behind;
            behind.t = preset.max_range;
            synth::IntersectGround(world.ground, origin, d, t, preset.max_range, behind);
            for (int i : candidates[static_cast<std::size_t>(col)])
              if (i != owner)
                synth::IntersectObject(world.objects[static_cast<std::size_t>(i)],
                                       k,
                                       world.ground,
                                       origin,
                                       d,
                                       t,
                                       preset.max_range,
                                       i,
                                       behind);
            if (behind.t < preset.max_range) {
              t = 0.5 * (t + behind.t);
              owner = -2;  // belongs to nothing: background, static
              kind = 3;
            }
          }
          t += noise(rng);
          const double w[3] = {origin[0] + t * d[0], origin[1] + t * d[1], origin[2] + t * d[2]};
          double p[3], moved_w[3], q[3];
          ToSensor(s0, w, p);  // every lidar's points are stored in the first lidar's frame
          const Object* agent =
              (owner >= 0 && world.objects[static_cast<std::size_t>(owner)].kind == Kind::kAgent)
                  ? &world.objects[static_cast<std::size_t>(owner)]
                  : nullptr;
          if (agent && has_next) {
            MoveWithObject(*agent, world.ground, k, w, moved_w);
          } else {
            moved_w[0] = w[0], moved_w[1] = w[1], moved_w[2] = w[2];
          }
          ToSensor(s1, moved_w, q);
          for (int a = 0; a < 3; ++a) {
            pts.push_back(static_cast<float>(p[a]));
            flow.push_back(static_cast<float>(q[a] - p[a]));
          }
          const bool is_ground = w[2] - world.ground.Height(w[0], w[1]) <= kGroundBand;
          ground.push_back(is_ground);
          category.push_back(agent ? agent->category : 0);
          instance.push_back(agent ? agent->instance : 0);
          hit_kind.push_back(kind);
          structure.push_back(owner >= 0 && !agent
                                  ? hit.structure
                                  : static_cast<std::uint8_t>(synth::kNoStructure));
          lidar_id.push_back(static_cast<std::uint8_t>(lidar.lidar_id));
          dt.push_back(static_cast<float>((static_cast<double>(col) / columns - 0.5) * 0.1));
        }
      }
    }

    const int64_t n = static_cast<int64_t>(ground.size());
    Frame f;
    f.scene = scene;
    f.timestamp_s = 1.6e9 + scene_index * 1000.0 + 0.1 * k;
    f.key = std::to_string(1600000000000000000LL +
                           static_cast<long long>(scene_index) * 1000000000000LL +
                           static_cast<long long>(k) * 100000000LL);
    f.points = torch::from_blob(pts.data(), {n, 3}, torch::kFloat32).clone();
    SensorPose stored = s0;
    stored.x += pose_xy(rng), stored.y += pose_xy(rng), stored.yaw += pose_yaw(rng);
    f.pose = PoseMatrix(preset.pose_noise_xy > 0 || preset.pose_noise_yaw_deg > 0 ? stored : s0);
    f.ground_mask = torch::empty({n}, torch::kBool);
    for (int64_t i = 0; i < n; ++i)
      f.ground_mask[i] = static_cast<bool>(ground[static_cast<std::size_t>(i)]);
    f.lidar_id = torch::from_blob(lidar_id.data(), {n}, torch::kUInt8).clone();
    f.lidar_dt = torch::from_blob(dt.data(), {n}, torch::kFloat32).clone();
    f.extra["synth_hit"] = torch::from_blob(hit_kind.data(), {n}, torch::kUInt8).clone();
    f.extra["synth_structure"] = torch::from_blob(structure.data(), {n}, torch::kUInt8).clone();
    // Visibility of every agent: [A, 3] int64 (instance, rays returning from it, rays crossing it).
    std::vector<int64_t> vis;
    for (int i = 0; i < n_objects; ++i) {
      const Object& o = world.objects[static_cast<std::size_t>(i)];
      if (o.kind != Kind::kAgent || hits_any[static_cast<std::size_t>(i)] == 0) continue;
      vis.insert(vis.end(),
                 {o.instance,
                  hits_nearest[static_cast<std::size_t>(i)],
                  hits_any[static_cast<std::size_t>(i)]});
    }
    f.extra["synth_visibility"] =
        torch::from_blob(vis.data(), {static_cast<int64_t>(vis.size() / 3), 3}, torch::kInt64)
            .clone();
    if (has_next) {
      f.flow = torch::from_blob(flow.data(), {n, 3}, torch::kFloat32).clone();
      f.flow_is_valid = torch::ones({n}, torch::kBool);
      f.flow_category = torch::from_blob(category.data(), {n}, torch::kUInt8).clone();
      f.instance_id = torch::from_blob(instance.data(), {n}, torch::kInt16).clone();
      torch::Tensor next_pose = PoseMatrix(s1);
      f.ego_motion = torch::linalg_inv(next_pose).matmul(PoseMatrix(s0));
      const torch::Tensor xy = f.points.slice(1, 0, 2).abs();
      f.eval_mask = (xy.select(1, 0) <= 50) & (xy.select(1, 1) <= 50) & f.ground_mask.logical_not();
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace teflow
