#include "teflow/geometry/ball_query.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

// A cell (i, j, l) of the uniform grid as one key, 21 bits per axis (±2^20 cells).
int64_t CellKey(int64_t i, int64_t j, int64_t l) {
  constexpr int64_t kOffset = int64_t{1} << 20, kMask = (int64_t{1} << 21) - 1;
  return (((i + kOffset) & kMask) << 42) | (((j + kOffset) & kMask) << 21) |
         ((l + kOffset) & kMask);
}

void RequirePoints(const torch::Tensor& t, const char* what) {
  if (t.dim() != 2 || t.size(1) != 3 || !t.is_floating_point() || !t.device().is_cpu()) {
    throw ShapeError(std::string("BallQuery: ") + what + " is " + c10::str(t.sizes()) + " " +
                     c10::str(t.scalar_type()) + "; expected [N, 3] floating point on the CPU");
  }
}

}  // namespace

torch::Tensor BallQuery(const torch::Tensor& queries,
                        const torch::Tensor& points,
                        double radius,
                        int64_t k,
                        int threads) {
  RequirePoints(queries, "queries");
  RequirePoints(points, "points");
  if (!(radius > 0) || !std::isfinite(radius) || k < 1) {
    throw ShapeError("BallQuery: radius " + std::to_string(radius) + ", k " + std::to_string(k) +
                     "; expected a finite radius > 0 and k >= 1");
  }
  const torch::Tensor q = queries.to(torch::kFloat32).contiguous();
  const torch::Tensor p = points.to(torch::kFloat32).contiguous();
  const int64_t nq = q.size(0), np = p.size(0);
  torch::Tensor out = torch::full({nq, k}, -1, torch::kInt64);
  if (nq == 0 || np == 0) return out;
  const float* qd = q.data_ptr<float>();
  const float* pd = p.data_ptr<float>();
  const double cell = radius;
  auto cell_of = [&](const float* x, int a) {
    return static_cast<int64_t>(std::floor(static_cast<double>(x[a]) / cell));
  };
  // Points sorted by (cell, index): each cell's rows are contiguous and ascending.
  std::vector<std::pair<int64_t, int64_t>> keyed(static_cast<std::size_t>(np));
  for (int64_t i = 0; i < np; ++i) {
    const float* x = pd + 3 * i;
    keyed[static_cast<std::size_t>(i)] = {CellKey(cell_of(x, 0), cell_of(x, 1), cell_of(x, 2)), i};
  }
  std::sort(keyed.begin(), keyed.end());
  std::unordered_map<int64_t, std::pair<int64_t, int64_t>> cells;
  for (int64_t b = 0; b < np;) {
    int64_t e = b;
    while (e < np &&
           keyed[static_cast<std::size_t>(e)].first == keyed[static_cast<std::size_t>(b)].first)
      ++e;
    cells.emplace(keyed[static_cast<std::size_t>(b)].first, std::make_pair(b, e));
    b = e;
  }
  // The points' coordinates in that order, one array per axis: a cell's scan reads memory in
  // sequence instead of gathering rows.
  std::vector<float> sx(static_cast<std::size_t>(np)), sy(sx.size()), sz(sx.size());
  std::vector<int64_t> sorted_index(sx.size());
  for (std::size_t s = 0; s < keyed.size(); ++s) {
    const float* y = pd + 3 * keyed[s].second;
    sx[s] = y[0];
    sy[s] = y[1];
    sz[s] = y[2];
    sorted_index[s] = keyed[s].second;
  }
  // Queries grouped by their cell: the 27 neighbour cells are looked up once per group, not once
  // per query.
  std::vector<std::pair<int64_t, int64_t>> query_keyed(static_cast<std::size_t>(nq));
  for (int64_t i = 0; i < nq; ++i) {
    const float* x = qd + 3 * i;
    query_keyed[static_cast<std::size_t>(i)] = {
        CellKey(cell_of(x, 0), cell_of(x, 1), cell_of(x, 2)), i};
  }
  std::sort(query_keyed.begin(), query_keyed.end());
  std::vector<int64_t> group_begin;
  for (int64_t b = 0; b < nq; ++b) {
    if (b == 0 || query_keyed[static_cast<std::size_t>(b)].first !=
                      query_keyed[static_cast<std::size_t>(b - 1)].first)
      group_begin.push_back(b);
  }
  group_begin.push_back(nq);
  const auto groups = static_cast<int64_t>(group_begin.size()) - 1;
  const float r2 = static_cast<float>(radius * radius);
  int64_t* od = out.data_ptr<int64_t>();
  ParallelBlocks(groups, WorkerCount(threads), 16, [&](int, int64_t g_begin, int64_t g_end) {
    std::vector<int64_t> found;
    std::vector<std::pair<int64_t, int64_t>> ranges;
    for (int64_t g = g_begin; g < g_end; ++g) {
      const int64_t first = group_begin[static_cast<std::size_t>(g)];
      const int64_t last = group_begin[static_cast<std::size_t>(g + 1)];
      const float* x0 = qd + 3 * query_keyed[static_cast<std::size_t>(first)].second;
      const int64_t ci = cell_of(x0, 0), cj = cell_of(x0, 1), cl = cell_of(x0, 2);
      ranges.clear();
      for (int64_t di = -1; di <= 1; ++di)
        for (int64_t dj = -1; dj <= 1; ++dj)
          for (int64_t dl = -1; dl <= 1; ++dl) {
            const auto it = cells.find(CellKey(ci + di, cj + dj, cl + dl));
            if (it != cells.end()) ranges.push_back(it->second);
          }
      std::size_t candidates = 0;
      for (const auto& [range_begin, range_end] : ranges)
        candidates += static_cast<std::size_t>(range_end - range_begin);
      found.resize(candidates);
      for (int64_t s_q = first; s_q < last; ++s_q) {
        const int64_t iq = query_keyed[static_cast<std::size_t>(s_q)].second;
        const float x = qd[3 * iq], y = qd[3 * iq + 1], z = qd[3 * iq + 2];
        // Branch-free compaction: every candidate is written, the count moves past the hits.
        const float *px = sx.data(), *py = sy.data(), *pz = sz.data();
        const int64_t* index = sorted_index.data();
        int64_t* hits = found.data();
        std::size_t count = 0;
        for (const auto& [range_begin, range_end] : ranges) {
          for (auto s = static_cast<std::size_t>(range_begin);
               s < static_cast<std::size_t>(range_end);
               ++s) {
            const float dx = px[s] - x, dy = py[s] - y, dz = pz[s] - z;
            hits[count] = index[s];
            count += dx * dx + dy * dy + dz * dz < r2 ? 1 : 0;
          }
        }
        const auto take = static_cast<std::ptrdiff_t>(std::min<std::size_t>(count, k));
        if (take == 0) continue;
        // The k smallest indices, ascending: a linear selection, then a sort of those k alone.
        if (static_cast<std::size_t>(take) < count)
          std::nth_element(found.begin(), found.begin() + take, found.begin() + count);
        std::sort(found.begin(), found.begin() + take);
        int64_t* row = od + iq * k;
        for (int64_t c = 0; c < k; ++c)
          row[c] = c < take ? found[static_cast<std::size_t>(c)] : found[0];
      }
    }
  });
  return out;
}

}  // namespace teflow
