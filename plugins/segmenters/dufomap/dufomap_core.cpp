#include "dufomap_core.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "teflow/core/parallel.hpp"

namespace teflow::plugins::dufo {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Amanatides–Woo traversal of the voxels along a + t·d from t = 0, for at most `steps` voxels
// (the first is a's voxel); visit(x, y, z) returns false to stop.
template <class Visit>
void Traverse(const double* a, const double* d, double resolution, int64_t steps, Visit visit) {
  int64_t v[3];
  double t_max[3], t_delta[3];
  int64_t step[3];
  for (int k = 0; k < 3; ++k) {
    v[k] = static_cast<int64_t>(std::floor(a[k] / resolution));
    if (d[k] > 0) {
      step[k] = 1;
      t_max[k] = ((static_cast<double>(v[k]) + 1) * resolution - a[k]) / d[k];
      t_delta[k] = resolution / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      t_max[k] = (static_cast<double>(v[k]) * resolution - a[k]) / d[k];
      t_delta[k] = -resolution / d[k];
    } else {
      step[k] = 0;
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    }
  }
  for (int64_t i = 0; i < steps; ++i) {
    if (!visit(v[0], v[1], v[2])) return;
    const int k =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    v[k] += step[k];
    t_max[k] += t_delta[k];
  }
}

int64_t VoxelSteps(const double* a, const double* b, double resolution) {
  int64_t n = 1;
  for (int k = 0; k < 3; ++k) {
    n += std::llabs(static_cast<int64_t>(std::floor(b[k] / resolution)) -
                    static_cast<int64_t>(std::floor(a[k] / resolution)));
  }
  return n;
}

const Block* Neighbour(const BlockBitset& set, int64_t key, int axis, int delta) {
  int64_t c[3];
  BlockCoords(key, c[0], c[1], c[2]);
  c[axis] += delta;
  return set.Find(BlockKey(c[0], c[1], c[2]));
}

// One erosion by radius 1 along `axis`: a voxel stays iff it and both neighbours along the axis
// are set.
BlockBitset ErodeAxis(const BlockBitset& in, int axis) {
  BlockBitset out;
  for (const auto& [key, block_ptr] : in.blocks()) {
    const Block& b = *block_ptr;
    const Block* lo = Neighbour(in, key, axis, -1);
    const Block* hi = Neighbour(in, key, axis, +1);
    Block e{};
    bool any = false;
    for (int z = 0; z < 64; ++z) {
      for (int y = 0; y < 64; ++y) {
        const int w = z * 64 + y;
        const uint64_t word = b[static_cast<std::size_t>(w)];
        if (word == 0) continue;
        uint64_t below, above;
        if (axis == 0) {
          below = (word << 1) | (lo ? (*lo)[static_cast<std::size_t>(w)] >> 63 : 0);
          above = (word >> 1) | (hi ? ((*hi)[static_cast<std::size_t>(w)] & 1) << 63 : 0);
        } else if (axis == 1) {
          below = y > 0 ? b[static_cast<std::size_t>(w - 1)]
                        : (lo ? (*lo)[static_cast<std::size_t>(z * 64 + 63)] : 0);
          above = y < 63 ? b[static_cast<std::size_t>(w + 1)]
                         : (hi ? (*hi)[static_cast<std::size_t>(z * 64)] : 0);
        } else {
          below = z > 0 ? b[static_cast<std::size_t>(w - 64)]
                        : (lo ? (*lo)[static_cast<std::size_t>(63 * 64 + y)] : 0);
          above = z < 63 ? b[static_cast<std::size_t>(w + 64)]
                         : (hi ? (*hi)[static_cast<std::size_t>(y)] : 0);
        }
        e[static_cast<std::size_t>(w)] = word & below & above;
        any = any || e[static_cast<std::size_t>(w)] != 0;
      }
    }
    if (any) out.Get(key) = e;
  }
  return out;
}

}  // namespace

BlockBitset Erode(const BlockBitset& set, int radius) {
  BlockBitset current;
  current.Or(set);
  for (int r = 0; r < radius; ++r) {
    for (int axis = 0; axis < 3; ++axis) current = ErodeAxis(current, axis);
  }
  return current;
}

int64_t DufoMap::VoxelOf(double c) const {
  return static_cast<int64_t>(std::floor(c / p_.resolution));
}

ScanTiming DufoMap::Integrate(const double* xyz, int64_t n, const double* origin) {
  ScanTiming timing;
  const auto t0 = Clock::now();
  const double res = p_.resolution;
  const int threads = std::max(1, p_.threads);
  // Goals: the centres of the distinct hit voxels.
  BlockBitset hit_voxels;
  for (int64_t i = 0; i < n; ++i)
    hit_voxels.Set(VoxelOf(xyz[i * 3]), VoxelOf(xyz[i * 3 + 1]), VoxelOf(xyz[i * 3 + 2]));
  std::vector<double> goals;
  for (const auto& [key, block] : hit_voxels.blocks()) {
    int64_t bx, by, bz;
    BlockCoords(key, bx, by, bz);
    for (int w = 0; w < kWordsPerBlock; ++w) {
      for (uint64_t word = (*block)[static_cast<std::size_t>(w)]; word != 0; word &= word - 1) {
        const int x = __builtin_ctzll(word);
        const int64_t vx = bx * kBlockSize + x, vy = by * kBlockSize + (w % 64),
                      vz = bz * kBlockSize + (w / 64);
        goals.insert(goals.end(),
                     {(static_cast<double>(vx) + 0.5) * res,
                      (static_cast<double>(vy) + 0.5) * res,
                      (static_cast<double>(vz) + 0.5) * res});
      }
    }
  }
  const auto goal_count = static_cast<int64_t>(goals.size() / 3);
  // H: the last d_s metres before every goal.
  std::vector<BlockBitset> hits(static_cast<std::size_t>(threads));
  ParallelBlocks(goal_count, threads, 512, [&](int t, int64_t begin, int64_t end) {
    BlockBitset& h = hits[static_cast<std::size_t>(t)];
    for (int64_t g = begin; g < end; ++g) {
      const double* goal = goals.data() + g * 3;
      double d[3] = {goal[0] - origin[0], goal[1] - origin[1], goal[2] - origin[2]};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double back = len > 0 ? std::min(p_.inflate_hits_dist, len) / len : 0.0;
      const double start[3] = {goal[0] - d[0] * back, goal[1] - d[1] * back, goal[2] - d[2] * back};
      for (double& c : d) c *= back;  // start + d = goal
      Traverse(start, d, res, VoxelSteps(start, goal, res), [&](int64_t x, int64_t y, int64_t z) {
        h.Set(x, y, z);
        return true;
      });
    }
  });
  for (int t = 1; t < threads; ++t) hits[0].Or(hits[static_cast<std::size_t>(t)]);
  const BlockBitset& hit_set = hits[0];
  const auto t1 = Clock::now();
  // F: rays from the origin, stopping at the first voxel of H (and going on d_p more).
  std::vector<BlockBitset> free(static_cast<std::size_t>(threads));
  const int64_t extra = p_.inflate_unknown_compensation ? p_.inflate_unknown : 0;
  ParallelBlocks(goal_count, threads, 512, [&](int t, int64_t begin, int64_t end) {
    BlockBitset& f = free[static_cast<std::size_t>(t)];
    BlockReader h(hit_set);
    for (int64_t g = begin; g < end; ++g) {
      const double* goal = goals.data() + g * 3;
      const double d[3] = {goal[0] - origin[0], goal[1] - origin[1], goal[2] - origin[2]};
      int64_t remaining = -1;  // steps left after the first hit voxel; -1 = none met yet
      Traverse(origin,
               d,
               res,
               VoxelSteps(origin, goal, res) + extra,
               [&](int64_t x, int64_t y, int64_t z) {
                 if (remaining == 0) return false;
                 f.Set(x, y, z);
                 if (remaining > 0) {
                   --remaining;
                 } else if (!p_.ray_passthrough_hits && h.Test(x, y, z)) {
                   remaining = extra;
                   if (remaining == 0) return false;
                 }
                 return true;
               });
    }
  });
  for (int t = 1; t < threads; ++t) free[0].Or(free[static_cast<std::size_t>(t)]);
  const auto t2 = Clock::now();
  // V = erode(F, d_p) \ H, into the sticky seen-free map.
  const BlockBitset eroded = Erode(free[0], std::clamp(p_.inflate_unknown, 0, 4));
  for (const auto& [key, block] : eroded.blocks()) {
    const Block* h = hit_set.Find(key);
    Block& target = seen_free_.Get(key);
    for (int w = 0; w < kWordsPerBlock; ++w) {
      target[static_cast<std::size_t>(w)] |=
          (*block)[static_cast<std::size_t>(w)] & ~(h ? (*h)[static_cast<std::size_t>(w)] : 0);
    }
  }
  const auto t3 = Clock::now();
  timing.hits_ms = Ms(t0, t1);
  timing.rays_ms = Ms(t1, t2);
  timing.void_ms = Ms(t2, t3);
  return timing;
}

void DufoMap::Segment(const double* xyz, int64_t n, uint8_t* dynamic) const {
  BlockReader seen(seen_free_);
  for (int64_t i = 0; i < n; ++i) {
    dynamic[i] =
        seen.Test(VoxelOf(xyz[i * 3]), VoxelOf(xyz[i * 3 + 1]), VoxelOf(xyz[i * 3 + 2])) ? 1 : 0;
  }
}

}  // namespace teflow::plugins::dufo
