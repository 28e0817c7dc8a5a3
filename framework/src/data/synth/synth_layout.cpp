// Lays out the synthetic street and integrates every trajectory (10 Hz frames).
//
// Street: a main road along x (2 or 3 lanes of 3.4 m each way, lanes at y = ±1.7, ±5.1, ±8.5,
// and a parking lane of 2.4 m: half width 9.2 or 12.6 m), its static structure
// (synth_structures.cpp: kerbs, street furniture, trees, fences, walls, buildings with depth, a
// back row) and a cross road along y at x = cross_x. Vehicles drive, creep or stand in the lanes (a
// share of them stopped, as in queues and at lights), parked vehicles fill a share of the curb
// slots, pedestrians walk or stand on the sidewalks in groups of 1-4 or cross, cyclists ride at the
// lane edge.
#include <algorithm>
#include <cmath>

#include "synth_world.hpp"

namespace teflow::synth {
namespace {

constexpr double kDt = 0.1;    // seconds per frame
constexpr int kSubsteps = 10;  // integration steps per frame
constexpr double kLane = 3.4, kParkingLane = 2.4;

// AV2 category indices (reference/data-and-evaluation.md §3.8).
constexpr std::uint8_t kRegularVehicle = 19, kTruck = 25, kBoxTruck = 6, kBus = 7, kTruckCab = 26,
                       kTrailer = 27, kPedestrian = 17, kBicyclist = 4;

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

// `expected` as a count: its whole part, plus one with the chance of its fractional part.
int Count(std::mt19937_64& rng, double expected) {
  const double whole = std::floor(expected);
  return static_cast<int>(whole) + (Chance(rng, expected - whole) ? 1 : 0);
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

double Uniform(std::mt19937_64& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}
bool Chance(std::mt19937_64& rng, double p) { return Uniform(rng, 0, 1) < p; }

Object MakeStatic(
    std::vector<Box> boxes, std::vector<Cylinder> cylinders, double x, double y, double yaw) {
  Object o;
  o.kind = Kind::kStatic;
  o.poses = {Pose2{x, y, yaw}};
  double r = 0.5;
  for (const Box& b : boxes) r = std::max(r, std::hypot(b.cx, b.cy) + std::hypot(b.hx, b.hy));
  for (const Cylinder& c : cylinders) r = std::max(r, std::hypot(c.cx, c.cy) + c.r);
  o.boxes = std::move(boxes);
  o.cylinders = std::move(cylinders);
  o.radius = r;
  return o;
}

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
  const int lanes = Chance(rng, 0.75) ? 2 : 3;  // per direction
  const double road_half = lanes * kLane + kParkingLane;
  {
    Motion ego;
    ego.start = Pose2{0.0, -kLane / 2, 0.0};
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

  auto near_cross = [&](double x, double margin) {
    return std::abs(x - cross_x) < road_half + margin;
  };
  AddStructures(rng, x_min, x_max, cross_x, road_half, world);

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
    const double lane = (static_cast<int>(Uniform(rng, 0, lanes)) + 0.5) * kLane;
    return direction > 0 ? -lane : lane;
  };

  // Parked vehicles in the curb slots (static, but labelled as annotated datasets label them):
  // mostly cars, some vans / box trucks and trucks.
  for (int side : {-1, 1}) {
    for (double x = x_min + Uniform(rng, 0, 4); x < x_max - 3;) {
      const double r = Uniform(rng, 0, 1);
      const std::uint8_t category = r < 0.92 ? kRegularVehicle : r < 0.98 ? kBoxTruck : kTruck;
      const double len = category == kRegularVehicle ? Uniform(rng, 4.2, 5.0)
                         : category == kBoxTruck     ? Uniform(rng, 5.5, 7.5)
                                                     : Uniform(rng, 7.0, 9.0);
      const double wid = category == kRegularVehicle ? Uniform(rng, 1.8, 2.0) : 2.4;
      const double hei =
          category == kRegularVehicle ? Uniform(rng, 1.4, 1.9) : Uniform(rng, 2.6, 3.4);
      if (!near_cross(x, 3.0 + len / 2) && Chance(rng, preset.parked_share)) {
        Object v = MakeBoxObject(Kind::kAgent, category, next_instance++, len, wid, hei);
        add_agent(v, {Pose2{x, side * (road_half - 0.2 - wid / 2), side > 0 ? M_PI : 0.0}});
      }
      x += len + Uniform(rng, 0.8, 2.5);
    }
  }
  // Moving vehicles: cars, trucks, buses (in the lanes; one in four on the cross road).
  // A share of them stand still for the whole clip (queues, lights; never in the ego's lane)
  // and a share creep at walking pace.
  // Large vehicles (len > 6 m) that move keep to the outer oncoming lane and the cross road: one
  // riding beside the ego for the whole clip would fill half its view.
  auto vehicle =
      [&](std::uint8_t category, double len, double wid, double hei, double vmin, double vmax) {
        int direction = 1;
        Pose2 start;
        const double behaviour = Uniform(rng, 0, 1);
        const bool stopped = behaviour < preset.stopped_share;
        const bool slow = !stopped && behaviour < preset.stopped_share + preset.slow_share;
        if (Chance(rng, 0.25)) {
          direction = Chance(rng, 0.5) ? 1 : -1;
          start = Pose2{cross_x + (direction > 0 ? kLane / 2 : -kLane / 2),
                        direction > 0 ? Uniform(rng, -60, -15) : Uniform(rng, 15, 60),
                        direction > 0 ? M_PI / 2 : -M_PI / 2};
        } else {
          double lane = random_lane(direction);
          if (!stopped && len > 6.0) lane = (lanes - 0.5) * kLane, direction = -1;
          if (stopped && std::abs(lane + kLane / 2) < 0.1) lane = -1.5 * kLane;  // not the ego's
          start = lane_start(lane, direction);
          // Nothing starts beside or behind the ego in its direction (it would ride along or
          // overtake it, filling the view).
          if (direction > 0 && start.x < 25.0) start.x = 25.0 + Uniform(rng, 0, x_max - 65.0);
        }
        Object o = MakeBoxObject(Kind::kAgent, category, next_instance++, len, wid, hei);
        if (stopped) {
          add_agent(o, std::vector<Pose2>(static_cast<std::size_t>(frames) + 1, start));
          return;
        }
        const double speed = slow ? Uniform(rng, 0.5, 3.0) : Uniform(rng, vmin, vmax);
        add_agent(o, Integrate(RoadMotion(rng, start, speed, duration, !slow), frames));
      };
  for (int i = 0; i < preset.cars; ++i)
    vehicle(kRegularVehicle,
            Uniform(rng, 4.2, 5.0),
            Uniform(rng, 1.8, 2.0),
            Uniform(rng, 1.4, 1.8),
            4,
            14);
  for (int i = 0, n = Count(rng, preset.trucks); i < n; ++i)
    vehicle(Chance(rng, 0.5) ? kTruck : kBoxTruck,
            Uniform(rng, 7, 9),
            2.5,
            Uniform(rng, 3.0, 3.6),
            3,
            10);
  for (int i = 0, n = Count(rng, preset.buses); i < n; ++i)
    vehicle(kBus, Uniform(rng, 11, 13), 2.6, 3.2, 3, 9);

  // Articulated truck: a cab pulling a trailer hinged 0.5 m behind it (kinematic trailer model).
  for (int i = 0, n = Count(rng, preset.articulated); i < n; ++i) {
    int direction = 1;
    double lane = random_lane(direction);
    lane = (lanes - 0.5) * kLane, direction = -1;  // outer oncoming, as the other large vehicles
    const Pose2 start = lane_start(lane, direction);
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

  // Pedestrians in groups of 1-4 (shares 0.5 / 0.25 / 0.15 / 0.1) along the sidewalks or
  // crossing the road; a share of the groups stand (waiting, talking).
  for (int placed = 0; placed < preset.pedestrians;) {
    const double g = Uniform(rng, 0, 1);
    const int group = std::min(preset.pedestrians - placed,
                               g < 0.5    ? 1
                               : g < 0.75 ? 2
                               : g < 0.9  ? 3
                                          : 4);
    Motion m;
    const int side = Chance(rng, 0.5) ? 1 : -1;
    const bool standing = Chance(rng, preset.standing_share);
    m.speed = standing ? 0.0 : Uniform(rng, 0.8, 1.6);
    m.max_speed = standing ? 0.0 : 2.2;
    if (!standing && Chance(rng, 0.3)) {  // cross the main road
      m.start = Pose2{
          Uniform(rng, 5, x_max * 0.6), side * (road_half + 1.0), side > 0 ? -M_PI / 2 : M_PI / 2};
    } else {
      m.start = Pose2{Uniform(rng, x_min + 5, x_max - 5),
                      side * (road_half + Uniform(rng, 0.8, 2.4)),
                      Chance(rng, 0.5) ? 0.0 : M_PI};
    }
    const double at = Uniform(rng, 0, std::max(0.5, duration * 0.6));
    const double kind = Uniform(rng, 0, 1);
    if (standing) {
    } else if (kind < 0.25) {
      m.phases = {{0, 0, 0}, {at, -2.0, 0}, {at + 2.0, 0, 0}, {at + 3.0, 1.0, 0}};  // stop and go
    } else if (kind < 0.5) {
      m.phases = {{0, 0, 0}, {at, 0, Uniform(rng, -1.0, 1.0)}, {at + 1.5, 0, 0}};  // turn
    } else if (kind < 0.65) {
      m.phases = {{0, 0.4, 0}, {at, -0.6, 0}};  // speed up, slow down
    }
    for (int member = 0; member < group; ++member, ++placed) {
      Motion own = m;  // side by side (walking) or around a spot (standing)
      const double along = standing ? Uniform(rng, -0.8, 0.8) : Uniform(rng, -0.3, 0.3);
      const double across = (member - 0.5 * (group - 1)) * Uniform(rng, 0.6, 0.9);
      own.start.x += along * std::cos(m.start.yaw) - across * std::sin(m.start.yaw);
      own.start.y += along * std::sin(m.start.yaw) + across * std::cos(m.start.yaw);
      if (standing) own.start.yaw += Uniform(rng, -M_PI, M_PI);
      Object o = MakeBoxObject(Kind::kAgent,
                               kPedestrian,
                               next_instance++,
                               Uniform(rng, 0.45, 0.65),
                               Uniform(rng, 0.4, 0.6),
                               Uniform(rng, 1.5, 1.9));
      add_agent(o, Integrate(own, frames));
    }
  }
  // Cyclists at the lane edge. A whole count draws no chance (the smoke world stays as it was).
  const int cyclists = preset.cyclists == std::floor(preset.cyclists)
                           ? static_cast<int>(preset.cyclists)
                           : Count(rng, preset.cyclists);
  for (int i = 0; i < cyclists; ++i) {
    int direction = 1;
    const double edge = lanes * kLane - 0.6;
    const Pose2 lane = lane_start(edge, 1);
    const bool forward = Chance(rng, 0.5);
    direction = forward ? 1 : -1;
    const Pose2 start{lane.x, forward ? -edge : edge, forward ? 0.0 : M_PI};
    Object o = MakeBoxObject(Kind::kAgent, kBicyclist, next_instance++, 1.8, 0.6, 1.75);
    add_agent(o, Integrate(RoadMotion(rng, start, Uniform(rng, 2.5, 7.0), duration, true), frames));
    (void)direction;
  }
  return world;
}

}  // namespace teflow::synth
