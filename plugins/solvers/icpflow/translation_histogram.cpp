// translation_histogram.cpp — see translation_histogram.hpp.
#include "translation_histogram.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "teflow/geometry/knn.hpp"

namespace teflow::plugins::icpflow {
namespace {

// torch.arange(start, end, step) in float32: ceil((end − start) / step) values start + k·step.
std::vector<float> Arange(double start, double end, double step) {
  const auto count = static_cast<int64_t>(std::ceil((end - start) / step));
  std::vector<float> values;
  for (int64_t k = 0; k < count; ++k)
    values.push_back(static_cast<float>(start + step * static_cast<double>(k)));
  return values;
}

// The cell of `value` on an axis [lo, hi) with `cells` cells, or −1 outside (float, as the
// reference).
int64_t Cell(float value, float lo, float hi, int64_t cells) {
  if (!(value >= lo && value < hi)) return -1;
  const auto p =
      static_cast<int64_t>(std::floor((value - lo) / (hi - lo) * static_cast<float>(cells)));
  return std::min(p, cells - 1);
}

}  // namespace

TranslationBins ReferenceBins(double range_xy, double cell) {
  constexpr double kEps = 1e-8;
  TranslationBins bins;
  bins.x = Arange(-range_xy, range_xy + cell - kEps, cell);
  bins.y = bins.x;
  bins.z = Arange(-cell, cell + cell - kEps, cell);
  return bins;
}

torch::Tensor TranslationHistogram(const torch::Tensor& src,
                                   const torch::Tensor& dst,
                                   const TranslationBins& bins) {
  const auto nx = static_cast<int64_t>(bins.x.size()), ny = static_cast<int64_t>(bins.y.size()),
             nz = static_cast<int64_t>(bins.z.size());
  torch::Tensor histogram = torch::zeros({nx, ny, nz}, torch::kFloat32);
  if (nx < 2 || ny < 2 || nz < 2 || src.size(0) == 0 || dst.size(0) == 0) return histogram;
  const float x_lo = bins.x.front(), x_hi = bins.x.back(), y_lo = bins.y.front(),
              y_hi = bins.y.back(), z_lo = bins.z.front(), z_hi = bins.z.back();
  // dst sorted by x, so each src point visits only the dst points whose x difference can land in
  // range.
  const auto s = src.accessor<float, 2>();
  const auto d = dst.accessor<float, 2>();
  std::vector<int64_t> order(static_cast<std::size_t>(dst.size(0)));
  std::iota(order.begin(), order.end(), int64_t{0});
  std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return d[a][0] < d[b][0]; });
  std::vector<float> sorted_x(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted_x[k] = d[order[k]][0];
  float* counts = histogram.data_ptr<float>();
  for (int64_t i = 0; i < src.size(0); ++i) {
    // Candidates with dst_x in [src_x + x_lo − 1e-3, src_x + x_hi + 1e-3]; the exact test is below.
    const auto first = std::lower_bound(sorted_x.begin(), sorted_x.end(), s[i][0] + x_lo - 1e-3f) -
                       sorted_x.begin();
    const auto last = std::upper_bound(sorted_x.begin(), sorted_x.end(), s[i][0] + x_hi + 1e-3f) -
                      sorted_x.begin();
    for (auto k = first; k < last; ++k) {
      const int64_t j = order[static_cast<std::size_t>(k)];
      const int64_t px = Cell(d[j][0] - s[i][0], x_lo, x_hi, nx);
      const int64_t py = Cell(d[j][1] - s[i][1], y_lo, y_hi, ny);
      const int64_t pz = Cell(d[j][2] - s[i][2], z_lo, z_hi, nz);
      if (px >= 0 && py >= 0 && pz >= 0) counts[(px * ny + py) * nz + pz] += 1.0f;
    }
  }
  return histogram;
}

std::vector<Eigen::Vector3d> HistogramPeaks(const torch::Tensor& histogram,
                                            const TranslationBins& bins,
                                            int64_t top_k,
                                            int64_t kernel) {
  const int64_t ny = histogram.size(1), nz = histogram.size(2);
  const torch::Tensor x = histogram.unsqueeze(0).unsqueeze(0);
  const torch::Tensor pooled =
      torch::max_pool3d(x,
                        {kernel, kernel, kernel},
                        {1, 1, 1},
                        {(kernel - 1) / 2, (kernel - 1) / 2, (kernel - 1) / 2});
  const torch::Tensor kept = (x * x.eq(pooled).to(torch::kFloat32)).flatten();
  const torch::Tensor order =
      std::get<1>(torch::sort(kept, /*stable=*/true, /*dim=*/0, /*descending=*/true));
  std::vector<Eigen::Vector3d> peaks;
  const int64_t count = std::min<int64_t>(top_k, kept.numel());
  for (int64_t k = 0; k < count; ++k) {
    const int64_t flat = order[k].item<int64_t>();
    const int64_t ix = flat / nz / ny, iy = flat / nz % ny, iz = flat % nz;
    peaks.emplace_back(bins.x[static_cast<std::size_t>(ix)],
                       bins.y[static_cast<std::size_t>(iy)],
                       bins.z[static_cast<std::size_t>(iz)]);
  }
  return peaks;
}

double MeanNearestDistance(const torch::Tensor& queries, const KdTree& tree) {
  if (queries.size(0) == 0) return 0.0;
  return tree.Query(queries, 1, 1).dist2.sqrt().mean().item<double>();
}

Eigen::Vector3d BestTranslation(const torch::Tensor& src,
                                const torch::Tensor& dst,
                                const KdTree& src_tree,
                                const KdTree& dst_tree,
                                std::vector<Eigen::Vector3d> candidates) {
  candidates.emplace_back(Eigen::Vector3d::Zero());
  double best_error = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& t : candidates) {
    const torch::Tensor shift = torch::tensor(
        {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())});
    const double error = std::min(MeanNearestDistance(src + shift, dst_tree),
                                  MeanNearestDistance(dst - shift, src_tree));
    if (error < best_error) best_error = error, best = t;
  }
  return best;
}

}  // namespace teflow::plugins::icpflow
