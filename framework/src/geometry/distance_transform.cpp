#include "teflow/geometry/distance_transform.hpp"

#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Where the parabolas rooted at p and q (p < q, both finite) intersect.
double Intersection(const double* f, int64_t p, int64_t q) {
  return ((f[q] + double(q * q)) - (f[p] + double(p * p))) / (2.0 * double(q - p));
}

// 1-D squared distance transform of f (n samples, unit spacing) into d: d[q] = min_p (q − p)² +
// f[p] (Felzenszwalb & Huttenlocher's lower envelope of parabolas). f may hold +inf.
void Envelope1d(
    const double* f, double* d, int64_t n, std::vector<int64_t>& v, std::vector<double>& z) {
  int64_t k = -1;
  for (int64_t q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    while (k >= 0 &&
           Intersection(f, v[static_cast<std::size_t>(k)], q) <= z[static_cast<std::size_t>(k)])
      --k;
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] =
        k == 0 ? -kInf : Intersection(f, v[static_cast<std::size_t>(k - 1)], q);
  }
  if (k < 0) {
    for (int64_t q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  int64_t j = 0;
  for (int64_t q = 0; q < n; ++q) {
    while (j < k && z[static_cast<std::size_t>(j + 1)] < double(q)) ++j;
    const int64_t p = v[static_cast<std::size_t>(j)];
    d[q] = double((q - p) * (q - p)) + f[p];
  }
}

// The transform along one axis of a [X, Y, Z] float64 volume (contiguous), in place.
void TransformAxis(double* volume, const std::array<int64_t, 3>& dims, int axis) {
  const int64_t n = dims[static_cast<std::size_t>(axis)];
  const std::array<int64_t, 3> stride{dims[1] * dims[2], dims[2], 1};
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const int64_t lines = dims[static_cast<std::size_t>(a)] * dims[static_cast<std::size_t>(b)];
  const int64_t step = stride[static_cast<std::size_t>(axis)];
  ParallelBlocks(lines, WorkerCount(0), 256, [&](int, int64_t begin, int64_t end) {
    std::vector<double> f(static_cast<std::size_t>(n)), d(static_cast<std::size_t>(n)),
        z(static_cast<std::size_t>(n) + 1);
    std::vector<int64_t> v(static_cast<std::size_t>(n));
    for (int64_t line = begin; line < end; ++line) {
      const int64_t ia = line / dims[static_cast<std::size_t>(b)],
                    ib = line % dims[static_cast<std::size_t>(b)];
      double* start = volume + ia * stride[static_cast<std::size_t>(a)] +
                      ib * stride[static_cast<std::size_t>(b)];
      for (int64_t i = 0; i < n; ++i) f[static_cast<std::size_t>(i)] = start[i * step];
      Envelope1d(f.data(), d.data(), n, v, z);
      for (int64_t i = 0; i < n; ++i) start[i * step] = d[static_cast<std::size_t>(i)];
    }
  });
}

void CheckOccupied(const torch::Tensor& occupied, double spacing) {
  if (!occupied.defined() || occupied.dim() != 3 || occupied.scalar_type() != torch::kBool) {
    throw ShapeError("distance transform: occupied must be [X, Y, Z] bool, got " +
                     (occupied.defined() ? c10::str(occupied.sizes(), " ", occupied.scalar_type())
                                         : std::string("undefined")));
  }
  if (!(spacing > 0.0))
    throw ShapeError("distance transform: spacing must be > 0, got " + std::to_string(spacing));
}

}  // namespace

torch::Tensor ExactDistanceTransform(const torch::Tensor& occupied, double spacing) {
  CheckOccupied(occupied, spacing);
  torch::Tensor volume =
      torch::where(
          occupied.cpu(), torch::zeros({}, torch::kFloat64), torch::full({}, kInf, torch::kFloat64))
          .contiguous();
  const std::array<int64_t, 3> dims{occupied.size(0), occupied.size(1), occupied.size(2)};
  if (volume.numel() > 0)
    for (int axis = 0; axis < 3; ++axis) TransformAxis(volume.data_ptr<double>(), dims, axis);
  return (volume.sqrt() * spacing).to(torch::kFloat32);
}

torch::Tensor BruteForceDistanceTransform(const torch::Tensor& occupied, double spacing) {
  CheckOccupied(occupied, spacing);
  const torch::Tensor cells =
      torch::nonzero(torch::ones_like(occupied)).to(torch::kFloat64);  // [XYZ, 3]
  const torch::Tensor full = torch::nonzero(occupied).to(torch::kFloat64);
  if (full.size(0) == 0)
    return torch::full(occupied.sizes(), std::numeric_limits<float>::infinity(), torch::kFloat32);
  const torch::Tensor d = torch::cdist(cells, full).amin(1) * spacing;
  return d.reshape(occupied.sizes()).to(torch::kFloat32);
}

DistanceGrid DistanceGrid::Build(const torch::Tensor& points,
                                 const std::array<double, 3>& lower,
                                 const std::array<double, 3>& upper,
                                 double grid_factor) {
  if (points.dim() != 2 || points.size(1) != 3) {
    throw ShapeError("distance grid: points must be [M, 3], got " + c10::str(points.sizes()));
  }
  if (!(grid_factor > 0.0))
    throw ShapeError("distance grid: grid_factor must be > 0, got " + std::to_string(grid_factor));
  DistanceGrid grid;
  grid.lower = lower;
  grid.grid_factor = grid_factor;
  std::vector<int64_t> dims(3);
  for (int a = 0; a < 3; ++a) {
    const std::size_t i = static_cast<std::size_t>(a);
    if (!(upper[i] >= lower[i]))
      throw ShapeError("distance grid: upper bound below lower bound on axis " + std::to_string(a));
    dims[i] = static_cast<int64_t>(std::ceil((upper[i] - lower[i]) * grid_factor)) + 2;
  }
  torch::Tensor occupied = torch::zeros(dims, torch::kBool);
  const torch::Tensor p = points.detach().cpu().to(torch::kFloat64);
  const torch::Tensor origin = torch::tensor({lower[0], lower[1], lower[2]}, torch::kFloat64);
  torch::Tensor index = ((p - origin) * grid_factor).round().to(torch::kLong);
  const torch::Tensor top = torch::tensor({dims[0] - 1, dims[1] - 1, dims[2] - 1}, torch::kLong);
  const torch::Tensor inside = (index >= 0).all(1) & (index <= top).all(1);
  index = index.index({inside});
  occupied.index_put_({index.select(1, 0), index.select(1, 1), index.select(1, 2)}, true);
  grid.distance = ExactDistanceTransform(occupied, 1.0 / grid_factor);
  return grid;
}

torch::Tensor DistanceGrid::Lookup(const torch::Tensor& queries) const {
  namespace F = torch::nn::functional;
  const int64_t nx = distance.size(0), ny = distance.size(1), nz = distance.size(2);
  const torch::Tensor origin = torch::tensor({lower[0], lower[1], lower[2]}, queries.options());
  const torch::Tensor top =
      torch::tensor({double(nx - 1), double(ny - 1), double(nz - 1)}, queries.options());
  torch::Tensor cell =
      torch::min(torch::max((queries - origin) * grid_factor, torch::zeros_like(top)), top);
  // grid_sample on a [1, 1, X, Y, Z] field takes (z, y, x) grid coordinates — the first indexes the
  // last axis — normalised to [-1, 1] with align_corners.
  const torch::Tensor safe_top = torch::clamp_min(top, 1.0);
  torch::Tensor normalised = cell * 2.0 / safe_top - 1.0;
  normalised = normalised.flip({1}).reshape({1, -1, 1, 1, 3});
  const torch::Tensor field = distance.to(queries.scalar_type()).reshape({1, 1, nx, ny, nz});
  return F::grid_sample(field,
                        normalised,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kBorder)
                            .align_corners(true))
      .reshape({-1});
}

}  // namespace teflow
