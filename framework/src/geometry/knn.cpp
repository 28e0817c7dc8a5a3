#include "teflow/geometry/knn.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <flann/flann.hpp>
#include <limits>
#include <vector>

#include "compact_kdtree.hpp"
#include "morton_order.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

void CheckPoints(const torch::Tensor& t, const char* what) {
  if (!t.defined() || t.dim() != 2 || t.size(1) != 3) {
    throw ShapeError(std::string("k-NN: ") + what + " must be [N, 3], got " +
                     (t.defined() ? c10::str(t.sizes()) : std::string("undefined")));
  }
}

// Converts the queries, puts them in a spatial order (spatially ordered queries descend the same
// branches one after another: `order` when given, else a Morton curve's from 4,096 queries), runs
// `search(queries, dist2, index, rows)` on blocks of 1,024 rows across the workers, and returns
// the results in the callers' order.
template <class Search>
KnnResult OrderedSearch(const torch::Tensor& queries,
                        int k,
                        int threads,
                        const torch::Tensor& given_order,
                        const Search& search) {
  torch::Tensor q = queries.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t n = q.size(0);
  torch::Tensor order;
  if (given_order.defined()) {
    if (given_order.dim() != 1 || given_order.size(0) != n ||
        given_order.scalar_type() != torch::kInt64) {
      throw ShapeError("k-NN: query_order must be [" + std::to_string(n) + "] int64, got " +
                       c10::str(given_order.sizes(), " ", given_order.scalar_type()));
    }
    order = given_order.to(torch::kCPU);
  } else if (n >= 4096) {
    order = detail::MortonOrder(q, 0.25f);
  }
  if (order.defined()) q = q.index_select(0, order);
  torch::Tensor dist2 = torch::empty({n, k}, torch::kFloat32);
  torch::Tensor index = torch::empty({n, k}, torch::kInt64);
  const float* qp = q.data_ptr<float>();
  float* dp = dist2.data_ptr<float>();
  int64_t* ip = index.data_ptr<int64_t>();
  ParallelBlocks(n, WorkerCount(threads), 1024, [&](int, int64_t begin, int64_t end) {
    search(qp + begin * 3, dp + begin * k, ip + begin * k, end - begin);
  });
  if (order.defined()) {
    dist2 = torch::empty_like(dist2).index_copy_(0, order, dist2);
    index = torch::empty_like(index).index_copy_(0, order, index);
  }
  return {dist2, index};
}

}  // namespace

struct KdTree::Impl {
  KnnBackend backend = KnnBackend::kCompact;
  torch::Tensor points;  // [M, 3] float32 contiguous, owned here (FLANN keeps a pointer)
  std::unique_ptr<detail::CompactKdTree> compact;
  std::unique_ptr<flann::KDTreeSingleIndex<flann::L2_Simple<float>>> flann;
};

KdTree::KdTree(const torch::Tensor& points, KnnBackend backend, int leaf_size, int threads)
    : impl_(std::make_unique<Impl>()) {
  CheckPoints(points, "points");
  impl_->backend = backend;
  impl_->points = points.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t m = impl_->points.size(0);
  if (backend == KnnBackend::kCompact) {
    impl_->compact = std::make_unique<detail::CompactKdTree>(
        impl_->points.data_ptr<float>(), m, leaf_size > 0 ? leaf_size : 24, WorkerCount(threads));
  } else if (m > 0) {
    flann::Matrix<float> data(impl_->points.data_ptr<float>(), static_cast<std::size_t>(m), 3);
    impl_->flann = std::make_unique<flann::KDTreeSingleIndex<flann::L2_Simple<float>>>(
        data, flann::KDTreeSingleIndexParams(leaf_size > 0 ? leaf_size : 32));
    impl_->flann->buildIndex();
  }
}

KdTree::~KdTree() = default;

int64_t KdTree::size() const { return impl_->points.size(0); }
KnnBackend KdTree::backend() const { return impl_->backend; }

torch::Tensor KdTree::LeafOrder() const {
  if (impl_->backend != KnnBackend::kCompact) return {};
  const std::vector<int64_t>& rows = impl_->compact->leaf_order();
  return torch::tensor(rows, torch::kInt64);
}

KnnResult KdTree::Query(const torch::Tensor& queries,
                        int k,
                        int threads,
                        const torch::Tensor& query_order) const {
  CheckPoints(queries, "queries");
  if (k < 1 || k > size()) {
    throw ShapeError("k-NN: k = " + std::to_string(k) + " must be in [1, " +
                     std::to_string(size()) + "] (indexed points)");
  }
  if (impl_->backend == KnnBackend::kCompact && k > detail::CompactKdTree::kMaxK) {
    throw ShapeError("k-NN: k = " + std::to_string(k) +
                     " exceeds the compact k-d tree's maximum of " +
                     std::to_string(detail::CompactKdTree::kMaxK) + "; use KnnBackend::kFlann");
  }
  if (impl_->backend == KnnBackend::kCompact) {
    return OrderedSearch(
        queries, k, threads, query_order, [&](const float* q, float* d, int64_t* i, int64_t rows) {
          for (int64_t r = 0; r < rows; ++r)
            impl_->compact->Query(q + r * 3, k, d + r * k, i + r * k);
        });
  }
  return OrderedSearch(
      queries, k, threads, query_order, [&](const float* q, float* d, int64_t* i, int64_t rows) {
        const auto n = static_cast<std::size_t>(rows), kk = static_cast<std::size_t>(k);
        std::vector<std::size_t> found(n * kk);
        flann::Matrix<float> query(const_cast<float*>(q), n, 3);
        flann::Matrix<std::size_t> idx(found.data(), n, kk);
        flann::Matrix<float> dist(d, n, kk);
        flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
        params.cores = 1;
        impl_->flann->knnSearch(query, idx, dist, kk, params);
        for (std::size_t j = 0; j < found.size(); ++j) i[j] = static_cast<int64_t>(found[j]);
      });
}

KnnResult KdTree::NearestWithin(const torch::Tensor& queries,
                                double max_dist2,
                                int threads,
                                const torch::Tensor& query_order) const {
  CheckPoints(queries, "queries");
  if (size() == 0 || impl_->backend == KnnBackend::kFlann) {
    if (size() == 0) {
      const int64_t n = queries.size(0);
      return {torch::full({n, 1}, std::numeric_limits<float>::infinity()),
              torch::full({n, 1}, -1, torch::kInt64)};
    }
    KnnResult r = Query(queries, 1, threads, query_order);
    const torch::Tensor far = r.dist2 > max_dist2;
    r.dist2.masked_fill_(far, std::numeric_limits<float>::infinity());
    r.index.masked_fill_(far, -1);
    return r;
  }
  const float bound =
      static_cast<float>(std::min<double>(max_dist2, std::numeric_limits<float>::max()));
  return OrderedSearch(
      queries, 1, threads, query_order, [&](const float* q, float* d, int64_t* i, int64_t rows) {
        for (int64_t r = 0; r < rows; ++r) impl_->compact->Nearest(q + r * 3, d + r, i + r, bound);
      });
}

KnnResult NearestNeighbors(const torch::Tensor& queries,
                           const torch::Tensor& points,
                           int k,
                           int threads,
                           KnnBackend backend) {
  return KdTree(points, backend, 0, threads).Query(queries, k, threads);
}

KnnResult BruteForceNearest(const torch::Tensor& queries, const torch::Tensor& points, int k) {
  CheckPoints(queries, "queries");
  CheckPoints(points, "points");
  if (k < 1 || k > points.size(0))
    throw ShapeError("k-NN: k = " + std::to_string(k) + " exceeds the points");
  const torch::Tensor q = queries.detach().to(torch::kFloat64),
                      p = points.detach().to(torch::kFloat64);
  std::vector<torch::Tensor> dists, indices;
  for (int64_t start = 0; start < q.size(0); start += 1024) {
    const torch::Tensor chunk = q.slice(0, start, std::min(start + 1024, q.size(0)));
    const torch::Tensor d = (chunk.unsqueeze(1) - p.unsqueeze(0)).pow(2).sum(2);  // [c, M]
    // Stable sort keeps the lower index first among equal distances.
    const auto sorted = d.sort(/*stable=*/true, /*dim=*/1, /*descending=*/false);
    dists.push_back(std::get<0>(sorted).slice(1, 0, k).to(torch::kFloat32));
    indices.push_back(std::get<1>(sorted).slice(1, 0, k));
  }
  if (dists.empty())
    return {torch::empty({0, k}, torch::kFloat32), torch::empty({0, k}, torch::kInt64)};
  return {torch::cat(dists), torch::cat(indices)};
}

}  // namespace teflow
