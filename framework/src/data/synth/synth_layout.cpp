// Lays out the synthetic street and integrates every trajectory (10 Hz frames).
//
// Street: a main road along x (half width 8 m: lanes at y = ±1.75 and ±5.0, parked cars at ±7.0),
// curbs at |y| = 8, sidewalks to |y| = 11 with poles and trees at |y| = 10.5, buildings beyond
// |y| = 13, and a cross road along y at x = cross_x. Agents drive in the lanes (some on the cross
// road), pedestrians walk on the sidewalks or cross, cyclists ride at the lane edge.
#include <algorithm>
#include <cmath>

#include "synth_world.hpp"

namespace teflow::synth {
namespace {

constexpr double kDt = 0.1;    // seconds per frame
constexpr int kSubsteps = 10;  // integration steps per frame
constexpr double kRoadHalf = 8.0;

// AV2 category indices (reference/data-and-evaluation.md §3.8).
constexpr std::uint8_t kRegularVehicle = 19, kTruck = 25, kBoxTruck = 6, kBus = 7, kTruckCab = 26,
                       kTrailer = 27, kPedestrian = 17, kBicyclist = 4;

double Uniform(std::mt19937_64& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}
bool Chance(std::mt19937_64& rng, double p) { return Uniform(rng, 0, 1) < p; }

// A motion phase: from time `start` (s), apply `accel` (m/s²) and `yaw_rate` (rad/s) until the
// next phase; speed stays within [0, max_speed].
struct Phase {
  double start = 0, accel = 0, yaw_rate = 0;
};

struct Motion {
  Pose2 start;
  double speed = 0, max_speed = 30;
  std::vector<Phase> phases;  // sorted by start
};

std::vector<Pose2> Integrate(const Motion& m, int frames) {
  std::vector<Pose2> poses;
  Pose2 p = m.start;
  double v = m.speed;
  const double h = kDt / kSubsteps;
  for (int k = 0; k <= frames; ++k) {
    poses.push_back(p);
    for (int s = 0; s < kSubsteps; ++s) {
      const double time = k * kDt + s * h;
      Phase phase;
      for (const Phase& ph : m.phases)
        if (ph.start <= time) phase = ph;
      v = std::clamp(v + phase.accel * h, 0.0, m.max_speed);
      p.yaw += (v > 0.05 ? phase.yaw_rate : 0.0) * h;
      p.x += v * std::cos(p.yaw) * h;
      p.y += v * std::sin(p.yaw) * h;
    }
  }
  return poses;
}

Object MakeBoxObject(Kind kind,
                     std::uint8_t category,
                     std::int16_t instance,
                     double length,
                     double width,
                     double height) {
  Object o;
  o.kind = kind;
  o.category = category;
  o.instance = instance;
  Box b;
  b.hx = length / 2;
  b.hy = width / 2;
  b.z0 = 0.0;
  b.z1 = height;
  o.boxes.push_back(b);
  o.radius = std::hypot(b.hx, b.hy);
  return o;
}

Object Static(const std::vector<Box>& boxes,
              const std::vector<Cylinder>& cylinders,
              double x,
              double y) {
  Object o;
  o.kind = Kind::kStatic;
  o.boxes = boxes;
  o.cylinders = cylinders;
  o.poses = {Pose2{x, y, 0}};
  double r = 0.5;
  for (const Box& b : boxes) r = std::max(r, std::hypot(b.cx, b.cy) + std::hypot(b.hx, b.hy));
  for (const Cylinder& c : cylinders) r = std::max(r, std::hypot(c.cx, c.cy) + c.r);
  o.radius = r;
  return o;
}

// Motion of a road user: cruise, accelerate, brake to a stop, or turn by `turn` radians.
Motion RoadMotion(std::mt19937_64& rng, Pose2 start, double speed, double duration, bool may_turn) {
  Motion m;
  m.start = start;
  m.speed = speed;
  m.max_speed = speed * 1.6 + 1.0;
  const double r = Uniform(rng, 0, 1);
  const double at = Uniform(rng, 0.0, std::max(0.5, duration * 0.5));
  if (r < 0.35) {
    m.phases = {{0, 0, 0}};  // cruise
  } else if (r < 0.55) {
    m.phases = {{0, 0, 0}, {at, Uniform(rng, 0.8, 2.5), 0}};  // accelerate
  } else if (r < 0.8) {
    m.phases = {{0, 0, 0}, {at, -Uniform(rng, 2.0, 4.5), 0}};  // brake, possibly to a stop
  } else if (may_turn) {
    const double radius = Uniform(rng, 10, 25), angle = (Chance(rng, 0.5) ? 1 : -1) * M_PI / 2;
    const double yaw_rate = std::copysign(speed / radius, angle);
    m.phases = {
        {0, -0.5, 0}, {at, 0, yaw_rate}, {at + std::abs(angle) / std::abs(yaw_rate), 0.5, 0}};
  } else {
    m.phases = {{0, 0, 0}};
  }
  return m;
}

}  // namespace

World BuildWorld(const SynthPreset& preset, std::mt19937_64& rng, int frames) {
  World world;
  world.ground.slope_x = Uniform(rng, -0.015, 0.015);
  world.ground.slope_y = Uniform(rng, -0.01, 0.01);
  const double duration = frames * kDt;

  // Ego: right lane, heading +x; cruise, stop and go, or turn onto the cross road.
  const double ego_speed = Uniform(rng, 5.0, 11.0);
  const double length = std::max(preset.street_length, 80.0 + 1.3 * ego_speed * duration);
  const double x_min = -60.0, x_max = length;
  const double cross_x = Uniform(rng, 25.0, std::min(60.0, x_max - 30.0));
  {
    Motion ego;
    ego.start = Pose2{0.0, -1.75, 0.0};
    ego.speed = ego_speed;
    ego.max_speed = 14.0;
    const double r = Uniform(rng, 0, 1);
    const double reach = std::max(0.5, (cross_x - 14.0) / ego_speed);  // time to the crossing
    if (r < 0.4) {
      ego.phases = {{0, 0.3, 0}};
    } else if (r < 0.7) {  // brake to a stop before the crossing, wait, go
      ego.phases = {
          {0, 0, 0}, {reach * 0.5, -3.0, 0}, {reach * 0.5 + ego_speed / 3.0 + 1.5, 1.5, 0}};
    } else {  // left turn onto the cross road (radius ~ 10 m)
      const double radius = 10.0;
      ego.phases = {{0, 0, 0},
                    {reach, 0, ego_speed / radius},
                    {reach + (M_PI / 2) * radius / ego_speed, 0, 0}};
    }
    world.ego = Integrate(ego, frames);
  }

  // Structures: curbs (segments), poles, trees, buildings along both sides, away from the crossing.
  auto near_cross = [&](double x, double margin) {
    return std::abs(x - cross_x) < kRoadHalf + margin;
  };
  for (int side : {-1, 1}) {
    for (double x = x_min; x < x_max; x += 20.0) {
      if (near_cross(x + 10.0, 2.0)) continue;
      Box curb;
      curb.cx = 0;
      curb.hx = 10.0;
      curb.hy = 0.15;
      curb.z1 = 0.15;
      world.objects.push_back(Static({curb}, {}, x + 10.0, side * (kRoadHalf + 0.15)));
    }
    for (double x = x_min + Uniform(rng, 0, 10); x < x_max; x += Uniform(rng, 12, 20)) {
      if (near_cross(x, 3.0)) continue;
      if (Chance(rng, 0.5)) {
        world.objects.push_back(
            Static({}, {Cylinder{0, 0, 0.12, 0, Uniform(rng, 5, 8)}}, x, side * 10.5));
      } else {
        const double crown = Uniform(rng, 1.2, 2.2);
        world.objects.push_back(
            Static({},
                   {Cylinder{0, 0, 0.2, 0, 2.6}, Cylinder{0, 0, crown, 2.4, 2.4 + 2 * crown}},
                   x,
                   side * 10.5));
      }
    }
    for (double x = x_min; x < x_max;) {
      const double w = Uniform(rng, 10, 26), depth = Uniform(rng, 8, 16), gap = Uniform(rng, 1, 8);
      const double cx = x + w / 2;
      if (!near_cross(cx, w / 2 + 4)) {
        Box b;
        b.hx = w / 2;
        b.hy = depth / 2;
        b.z1 = Uniform(rng, 5, 22);
        world.objects.push_back(
            Static({b}, {}, cx, side * (13.0 + depth / 2 + Uniform(rng, 0, 3))));
      }
      x += w + gap;
    }
    // Buildings along the cross road.
    for (double y = 13.0; y < 70.0; y += Uniform(rng, 14, 24)) {
      for (int cross_side : {-1, 1}) {
        Box b;
        b.hx = Uniform(rng, 4, 8);
        b.hy = Uniform(rng, 5, 10);
        b.z1 = Uniform(rng, 5, 18);
        world.objects.push_back(
            Static({b}, {}, cross_x + cross_side * (kRoadHalf + 5.0 + b.hx), side * (y + b.hy)));
      }
    }
  }

  std::int16_t next_instance = 1;
  auto add_agent = [&](Object o, const std::vector<Pose2>& poses) {
    o.poses = poses;
    world.objects.push_back(std::move(o));
  };
  auto lane_start = [&](double lane_y, int direction) {
    const double x =
        direction > 0 ? Uniform(rng, x_min + 10, x_max - 40) : Uniform(rng, x_min + 40, x_max - 10);
    return Pose2{x, lane_y, direction > 0 ? 0.0 : M_PI};
  };
  auto random_lane = [&](int& direction) {
    direction = Chance(rng, 0.5) ? 1 : -1;
    const double lane = Chance(rng, 0.5) ? 1.75 : 5.0;
    return direction > 0 ? -lane : lane;
  };

  // Parked cars along the curbs (static, but REGULAR_VEHICLE as annotated datasets label them).
  for (int i = 0; i < preset.parked; ++i) {
    const int side = Chance(rng, 0.5) ? 1 : -1;
    double x = Uniform(rng, x_min + 5, x_max - 5);
    if (near_cross(x, 3.0)) x += 2 * kRoadHalf + 8.0;
    Object car = MakeBoxObject(Kind::kAgent,
                               kRegularVehicle,
                               next_instance++,
                               Uniform(rng, 4.2, 4.9),
                               1.9,
                               Uniform(rng, 1.4, 1.7));
    add_agent(car, {Pose2{x, side * 7.0, side > 0 ? M_PI : 0.0}});
  }
  // Moving vehicles: cars, trucks, buses (in the lanes; one in four on the cross road).
  auto vehicle =
      [&](std::uint8_t category, double len, double wid, double hei, double vmin, double vmax) {
        int direction = 1;
        Pose2 start;
        if (Chance(rng, 0.25)) {
          direction = Chance(rng, 0.5) ? 1 : -1;
          start = Pose2{cross_x + (direction > 0 ? 1.75 : -1.75),
                        direction > 0 ? Uniform(rng, -60, -15) : Uniform(rng, 15, 60),
                        direction > 0 ? M_PI / 2 : -M_PI / 2};
        } else {
          start = lane_start(random_lane(direction), direction);
        }
        Object o = MakeBoxObject(Kind::kAgent, category, next_instance++, len, wid, hei);
        add_agent(
            o, Integrate(RoadMotion(rng, start, Uniform(rng, vmin, vmax), duration, true), frames));
      };
  for (int i = 0; i < preset.cars; ++i)
    vehicle(kRegularVehicle,
            Uniform(rng, 4.2, 5.0),
            Uniform(rng, 1.8, 2.0),
            Uniform(rng, 1.4, 1.8),
            4,
            14);
  for (int i = 0; i < preset.trucks; ++i)
    vehicle(Chance(rng, 0.5) ? kTruck : kBoxTruck,
            Uniform(rng, 7, 9),
            2.5,
            Uniform(rng, 3.0, 3.6),
            3,
            10);
  for (int i = 0; i < preset.buses; ++i) vehicle(kBus, Uniform(rng, 11, 13), 2.6, 3.2, 3, 9);

  // Articulated truck: a cab pulling a trailer hinged 0.5 m behind it (kinematic trailer model).
  for (int i = 0; i < preset.articulated; ++i) {
    int direction = 1;
    const Pose2 start = lane_start(random_lane(direction), direction);
    Motion m = RoadMotion(rng, start, Uniform(rng, 3, 9), duration, false);
    // Make it turn often: the articulation is the point of this agent.
    if (Chance(rng, 0.6))
      m.phases = {{0, 0, 0},
                  {Uniform(rng, 0, duration * 0.3), 0, std::copysign(0.15, Uniform(rng, -1, 1))}};
    const std::vector<Pose2> cab = Integrate(m, frames);
    const double cab_len = 6.0, trailer_len = 12.0;
    std::vector<Pose2> trailer;
    double trailer_yaw = cab[0].yaw;
    for (std::size_t k = 0; k < cab.size(); ++k) {
      if (k > 0) {
        const double step = std::hypot(cab[k].x - cab[k - 1].x, cab[k].y - cab[k - 1].y);
        trailer_yaw += step / trailer_len * std::sin(cab[k].yaw - trailer_yaw);
      }
      const double hinge_x = cab[k].x - (cab_len / 2 + 0.5) * std::cos(cab[k].yaw);
      const double hinge_y = cab[k].y - (cab_len / 2 + 0.5) * std::sin(cab[k].yaw);
      trailer.push_back(Pose2{hinge_x - trailer_len / 2 * std::cos(trailer_yaw),
                              hinge_y - trailer_len / 2 * std::sin(trailer_yaw),
                              trailer_yaw});
    }
    add_agent(MakeBoxObject(Kind::kAgent, kTruckCab, next_instance++, cab_len, 2.5, 3.6), cab);
    add_agent(MakeBoxObject(Kind::kAgent, kTrailer, next_instance++, trailer_len, 2.5, 3.9),
              trailer);
  }

  // Pedestrians: along the sidewalks, crossing the road, stopping, turning.
  for (int i = 0; i < preset.pedestrians; ++i) {
    Motion m;
    const int side = Chance(rng, 0.5) ? 1 : -1;
    const double r = Uniform(rng, 0, 1);
    m.speed = Uniform(rng, 0.8, 1.8);
    m.max_speed = 2.2;
    if (r < 0.3) {  // cross the main road
      m.start = Pose2{Uniform(rng, 5, x_max * 0.6), side * 9.0, side > 0 ? -M_PI / 2 : M_PI / 2};
    } else {
      m.start = Pose2{Uniform(rng, x_min + 5, x_max - 5),
                      side * Uniform(rng, 8.8, 10.0),
                      Chance(rng, 0.5) ? 0.0 : M_PI};
    }
    const double at = Uniform(rng, 0, std::max(0.5, duration * 0.6));
    const double kind = Uniform(rng, 0, 1);
    if (kind < 0.25) {
      m.phases = {{0, 0, 0}, {at, -2.0, 0}, {at + 2.0, 0, 0}, {at + 3.0, 1.0, 0}};  // stop and go
    } else if (kind < 0.5) {
      m.phases = {{0, 0, 0}, {at, 0, Uniform(rng, -1.0, 1.0)}, {at + 1.5, 0, 0}};  // turn
    } else if (kind < 0.65) {
      m.phases = {{0, 0.4, 0}, {at, -0.6, 0}};  // speed up, slow down
    }
    Object o = MakeBoxObject(Kind::kAgent,
                             kPedestrian,
                             next_instance++,
                             Uniform(rng, 0.45, 0.65),
                             Uniform(rng, 0.4, 0.6),
                             Uniform(rng, 1.5, 1.9));
    add_agent(o, Integrate(m, frames));
  }
  // Cyclists at the lane edge.
  for (int i = 0; i < preset.cyclists; ++i) {
    int direction = 1;
    const Pose2 lane = lane_start(3.4, 1);
    const bool forward = Chance(rng, 0.5);
    direction = forward ? 1 : -1;
    const Pose2 start{lane.x, forward ? -3.4 : 3.4, forward ? 0.0 : M_PI};
    Object o = MakeBoxObject(Kind::kAgent, kBicyclist, next_instance++, 1.8, 0.6, 1.75);
    add_agent(o, Integrate(RoadMotion(rng, start, Uniform(rng, 2.5, 7.0), duration, true), frames));
    (void)direction;
  }
  return world;
}

}  // namespace teflow::synth
