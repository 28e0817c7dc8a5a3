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
  const float r2 = static_cast<float>(radius * radius);
  int64_t* od = out.data_ptr<int64_t>();
  ParallelBlocks(nq, WorkerCount(threads), 256, [&](int, int64_t begin, int64_t end) {
    std::vector<int64_t> found;
    for (int64_t iq = begin; iq < end; ++iq) {
      const float* x = qd + 3 * iq;
      const int64_t ci = cell_of(x, 0), cj = cell_of(x, 1), cl = cell_of(x, 2);
      found.clear();
      for (int64_t di = -1; di <= 1; ++di)
        for (int64_t dj = -1; dj <= 1; ++dj)
          for (int64_t dl = -1; dl <= 1; ++dl) {
            const auto it = cells.find(CellKey(ci + di, cj + dj, cl + dl));
            if (it == cells.end()) continue;
            for (int64_t s = it->second.first; s < it->second.second; ++s) {
              const int64_t j = keyed[static_cast<std::size_t>(s)].second;
              const float* y = pd + 3 * j;
              const float dx = y[0] - x[0], dy = y[1] - x[1], dz = y[2] - x[2];
              if (dx * dx + dy * dy + dz * dz < r2) found.push_back(j);
            }
          }
      if (found.empty()) continue;
      const auto take = static_cast<std::ptrdiff_t>(std::min<std::size_t>(found.size(), k));
      std::partial_sort(found.begin(), found.begin() + take, found.end());
      int64_t* row = od + iq * k;
      for (int64_t c = 0; c < k; ++c)
        row[c] = c < take ? found[static_cast<std::size_t>(c)] : found[0];
    }
  });
  return out;
}

}  // namespace teflow
