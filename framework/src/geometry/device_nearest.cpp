#include "teflow/geometry/device_nearest.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <limits>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

std::atomic<SearchPath> g_auto_path{SearchPath::kAuto};  // what kAuto means; kAuto = by device

constexpr int64_t kBlockPairs = int64_t{1} << 24;  // query-point distances held at once
constexpr int64_t kExtraCandidates = 4;            // re-ranked exactly beyond the k wanted

void CheckCloud(const torch::Tensor& t, const char* what) {
  if (!t.defined() || t.dim() != 2 || t.size(1) != 3) {
    throw ShapeError(std::string("nearest neighbours: ") + what + " must be [N, 3], got " +
                     (t.defined() ? c10::str(t.sizes()) : std::string("undefined")));
  }
}

}  // namespace

KnnResult TorchNearest(const torch::Tensor& queries, const torch::Tensor& points, int k) {
  CheckCloud(queries, "queries");
  CheckCloud(points, "points");
  const int64_t n = queries.size(0), m = points.size(0);
  if (k < 1 || k > m)
    throw ShapeError("k-NN: k = " + std::to_string(k) + " must be in [1, " + std::to_string(m) +
                     "]");
  torch::NoGradGuard no_grad;
  const torch::Device device = queries.device();
  const torch::Tensor p32 = points.detach().to(device, torch::kFloat32);
  const torch::Tensor centre = p32.mean(0, /*keepdim=*/true);
  const torch::Tensor p = p32 - centre, q_all = queries.detach().to(torch::kFloat32) - centre;
  const torch::Tensor p_norm = p.pow(2).sum(1);  // [M]
  const int64_t candidates = std::min<int64_t>(m, k + kExtraCandidates);
  const int64_t block = std::max<int64_t>(1, kBlockPairs / std::max<int64_t>(1, m));
  KnnResult out{torch::empty({n, k}, torch::TensorOptions().dtype(torch::kFloat32).device(device)),
                torch::empty({n, k}, torch::TensorOptions().dtype(torch::kInt64).device(device))};
  for (int64_t begin = 0; begin < n; begin += block) {
    const int64_t rows = std::min(block, n - begin);
    const torch::Tensor q = q_all.narrow(0, begin, rows);
    // ‖q‖² + ‖p‖² − 2 q·pᵀ, [rows, M]
    const torch::Tensor approx =
        torch::addmm(p_norm.unsqueeze(0), q, p.t(), /*beta=*/1, /*alpha=*/-2) +
        q.pow(2).sum(1, /*keepdim=*/true);
    const torch::Tensor pick =
        std::get<1>(approx.topk(candidates, 1, /*largest=*/false, /*sorted=*/false));
    const torch::Tensor exact =
        (q.unsqueeze(1) - p.index_select(0, pick.reshape({-1})).view({rows, candidates, 3}))
            .pow(2)
            .sum(2);  // [rows, candidates]
    const auto [best, order] = exact.topk(k, 1, /*largest=*/false, /*sorted=*/true);
    out.dist2.narrow(0, begin, rows).copy_(best);
    out.index.narrow(0, begin, rows).copy_(pick.gather(1, order));
  }
  return out;
}

KnnResult TorchNearestWithin(const torch::Tensor& queries,
                             const torch::Tensor& points,
                             double max_dist2) {
  CheckCloud(queries, "queries");
  CheckCloud(points, "points");
  const auto options = torch::TensorOptions().device(queries.device());
  if (points.size(0) == 0) {
    return {torch::full({queries.size(0), 1},
                        std::numeric_limits<float>::infinity(),
                        options.dtype(torch::kFloat32)),
            torch::full({queries.size(0), 1}, -1, options.dtype(torch::kInt64))};
  }
  KnnResult r = TorchNearest(queries, points, 1);
  const torch::Tensor far = r.dist2 > max_dist2;
  r.dist2.masked_fill_(far, std::numeric_limits<float>::infinity());
  r.index.masked_fill_(far, -1);
  return r;
}

bool UsesTorchSearch(SearchPath path, const torch::Tensor& queries) {
  if (path == SearchPath::kAuto) path = g_auto_path.load();
  if (path == SearchPath::kAuto) return queries.is_cuda();
  return path == SearchPath::kTorch;
}

KnnResult NearestOnDevice(const torch::Tensor& queries,
                          const torch::Tensor& points,
                          int k,
                          SearchPath path,
                          int threads) {
  if (UsesTorchSearch(path, queries)) return TorchNearest(queries, points, k);
  KnnResult r = NearestNeighbors(queries, points, k, threads);
  return {r.dist2.to(queries.device()), r.index.to(queries.device())};
}

KnnResult NearestWithinOnDevice(const torch::Tensor& queries,
                                const torch::Tensor& points,
                                double max_dist2,
                                SearchPath path,
                                int threads) {
  if (UsesTorchSearch(path, queries)) return TorchNearestWithin(queries, points, max_dist2);
  KnnResult r =
      KdTree(points, KnnBackend::kCompact, 0, threads).NearestWithin(queries, max_dist2, threads);
  return {r.dist2.to(queries.device()), r.index.to(queries.device())};
}

ScopedSearchPath::ScopedSearchPath(SearchPath path) : previous_(g_auto_path.exchange(path)) {}
ScopedSearchPath::~ScopedSearchPath() { g_auto_path.store(previous_); }

}  // namespace teflow
