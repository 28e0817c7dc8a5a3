#include "teflow/geometry/knn.hpp"

#include <flann/flann.hpp>

#include <algorithm>
#include <thread>
#include <vector>

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

void CheckPoints(const torch::Tensor& t, const char* what) {
  if (!t.defined() || t.dim() != 2 || t.size(1) != 3) {
    throw ShapeError(std::string("k-NN: ") + what + " must be [N, 3], got " +
                     (t.defined() ? c10::str(t.sizes()) : std::string("undefined")));
  }
}

}  // namespace

struct KdTree::Impl {
  torch::Tensor points;  // [M, 3] float32 contiguous, owned here (FLANN keeps a pointer)
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index;
};

KdTree::KdTree(const torch::Tensor& points, int leaf_size) : impl_(std::make_unique<Impl>()) {
  CheckPoints(points, "points");
  impl_->points = points.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  if (impl_->points.size(0) > 0) {
    flann::Matrix<float> data(impl_->points.data_ptr<float>(), static_cast<std::size_t>(impl_->points.size(0)), 3);
    impl_->index = std::make_unique<flann::Index<flann::L2_Simple<float>>>(data, flann::KDTreeSingleIndexParams(leaf_size));
    impl_->index->buildIndex();
  }
}

KdTree::~KdTree() = default;

int64_t KdTree::size() const { return impl_->points.size(0); }

KnnResult KdTree::Query(const torch::Tensor& queries, int k, int threads) const {
  CheckPoints(queries, "queries");
  if (k < 1 || k > size()) {
    throw ShapeError("k-NN: k = " + std::to_string(k) + " must be in [1, " + std::to_string(size()) + "] (indexed points)");
  }
  const torch::Tensor q = queries.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t n = q.size(0);
  KnnResult out;
  out.dist2 = torch::empty({n, k}, torch::kFloat32);
  torch::Tensor index = torch::empty({n, k}, torch::kInt64);
  if (n == 0) {
    out.index = index;
    return out;
  }
  int workers = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  workers = static_cast<int>(std::min<int64_t>(workers, (n + 2047) / 2048));  // small batches: one thread
  auto run = [&](int64_t begin, int64_t end) {
    std::vector<std::size_t> indices(static_cast<std::size_t>((end - begin) * k));
    flann::Matrix<float> query(q.data_ptr<float>() + begin * 3, static_cast<std::size_t>(end - begin), 3);
    flann::Matrix<std::size_t> idx(indices.data(), static_cast<std::size_t>(end - begin), static_cast<std::size_t>(k));
    flann::Matrix<float> dist(out.dist2.data_ptr<float>() + begin * k, static_cast<std::size_t>(end - begin),
                              static_cast<std::size_t>(k));
    flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
    params.cores = 1;
    impl_->index->knnSearch(query, idx, dist, static_cast<std::size_t>(k), params);
    int64_t* target = index.data_ptr<int64_t>() + begin * k;
    for (std::size_t i = 0; i < indices.size(); ++i) target[i] = static_cast<int64_t>(indices[i]);
  };
  if (workers <= 1) {
    run(0, n);
  } else {
    std::vector<std::thread> pool;
    const int64_t chunk = (n + workers - 1) / workers;
    for (int w = 0; w < workers; ++w) {
      const int64_t begin = w * chunk, end = std::min(n, begin + chunk);
      if (begin < end) pool.emplace_back(run, begin, end);
    }
    for (auto& t : pool) t.join();
  }
  out.index = index;
  return out;
}

KnnResult NearestNeighbors(const torch::Tensor& queries, const torch::Tensor& points, int k, int threads) {
  return KdTree(points).Query(queries, k, threads);
}

KnnResult BruteForceNearest(const torch::Tensor& queries, const torch::Tensor& points, int k) {
  CheckPoints(queries, "queries");
  CheckPoints(points, "points");
  if (k < 1 || k > points.size(0)) throw ShapeError("k-NN: k = " + std::to_string(k) + " exceeds the points");
  const torch::Tensor q = queries.detach().to(torch::kFloat64), p = points.detach().to(torch::kFloat64);
  std::vector<torch::Tensor> dists, indices;
  for (int64_t start = 0; start < q.size(0); start += 1024) {
    const torch::Tensor chunk = q.slice(0, start, std::min(start + 1024, q.size(0)));
    const torch::Tensor d = (chunk.unsqueeze(1) - p.unsqueeze(0)).pow(2).sum(2);  // [c, M]
    // Stable sort keeps the lower index first among equal distances.
    const auto sorted = d.sort(/*stable=*/true, /*dim=*/1, /*descending=*/false);
    dists.push_back(std::get<0>(sorted).slice(1, 0, k).to(torch::kFloat32));
    indices.push_back(std::get<1>(sorted).slice(1, 0, k));
  }
  if (dists.empty()) return {torch::empty({0, k}, torch::kFloat32), torch::empty({0, k}, torch::kInt64)};
  return {torch::cat(dists), torch::cat(indices)};
}

}  // namespace teflow
