// SparseTensor checks and the per-input rulebook cache (teflow/nn/sparse_tensor.hpp).
#include "teflow/nn/sparse_tensor.hpp"

#include <torch/torch.h>

#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "conv_profile_internal.hpp"
#include "teflow/core/error.hpp"

namespace teflow::sparse {

SparseTensor SparseTensor::Create(torch::Tensor features,
                                  torch::Tensor coords,
                                  std::vector<int64_t> spatial_shape,
                                  int64_t batch_size) {
  const int64_t d = static_cast<int64_t>(spatial_shape.size());
  if (d < 1) throw ShapeError("sparse tensor: spatial_shape needs at least one axis");
  if (!coords.defined() || coords.dim() != 2 || coords.size(1) != d + 1) {
    throw ShapeError("sparse tensor: coords must be [N, " + std::to_string(d + 1) +
                     "] (batch, then " + std::to_string(d) + " spatial axes), got " +
                     (coords.defined() ? c10::str(coords.sizes()) : std::string("undefined")));
  }
  if (!features.defined() || features.dim() != 2 || features.size(0) != coords.size(0)) {
    throw ShapeError("sparse tensor: features must be [" + std::to_string(coords.size(0)) +
                     ", C], got " +
                     (features.defined() ? c10::str(features.sizes()) : std::string("undefined")));
  }
  coords = coords.to(torch::kCPU, torch::kInt32).contiguous();
  const int32_t* c = coords.data_ptr<int32_t>();
  for (int64_t i = 0; i < coords.size(0); ++i) {
    const int32_t* row = c + i * (d + 1);
    if (row[0] < 0 || row[0] >= batch_size) {
      throw ShapeError("sparse tensor: row " + std::to_string(i) + " has batch index " +
                       std::to_string(row[0]) + ", accepted [0, " + std::to_string(batch_size) +
                       ")");
    }
    for (int64_t a = 0; a < d; ++a) {
      if (row[a + 1] < 0 || row[a + 1] >= spatial_shape[a]) {
        throw ShapeError("sparse tensor: row " + std::to_string(i) + " axis " + std::to_string(a) +
                         " coordinate " + std::to_string(row[a + 1]) + " is outside [0, " +
                         std::to_string(spatial_shape[a]) + ")");
      }
    }
  }
  SparseTensor t;
  t.features = std::move(features);
  t.coords = std::move(coords);
  t.spatial_shape = std::move(spatial_shape);
  t.batch_size = batch_size;
  t.cache = std::make_shared<IndexCache>();
  return t;
}

SparseTensor SparseTensor::Replace(torch::Tensor new_features) const {
  if (!new_features.defined() || new_features.dim() != 2 || new_features.size(0) != rows()) {
    throw ShapeError(
        "sparse tensor: replacement features must be [" + std::to_string(rows()) + ", C], got " +
        (new_features.defined() ? c10::str(new_features.sizes()) : std::string("undefined")));
  }
  SparseTensor t = *this;
  t.features = std::move(new_features);
  return t;
}

torch::Tensor SparseTensor::Keys() const {
  torch::Tensor key = coords.select(1, 0).to(torch::kInt64);
  for (int a = 0; a < dims(); ++a)
    key = key * spatial_shape[a] + coords.select(1, a + 1).to(torch::kInt64);
  return key;
}

// Entries keyed by the identity of a level's coords tensor (kept alive by the entry, so the
// address cannot be reused) and the kernel.
struct IndexCache::Impl {
  using Key = std::pair<const void*, std::vector<int64_t>>;
  std::mutex mutex;
  std::map<Key, std::pair<torch::Tensor, Rulebook>> submanifold;
  std::map<Key, std::pair<torch::Tensor, Downsampled>> strided;
  std::map<Key, Rulebook> inverse;
  int64_t builds = 0;
};

IndexCache::IndexCache() : impl_(std::make_unique<Impl>()) {}
IndexCache::~IndexCache() = default;

int64_t IndexCache::builds() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->builds;
}

const Rulebook& IndexCache::Submanifold(const SparseTensor& x, const std::vector<int64_t>& kernel) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Impl::Key key{x.coords.unsafeGetTensorImpl(), kernel};
  auto it = impl_->submanifold.find(key);
  if (it == impl_->submanifold.end()) {
    detail::ProfileScope scope(detail::ProfilePart::kRulebook);
    it = impl_->submanifold
             .emplace(
                 key,
                 std::make_pair(x.coords, SubmanifoldRulebook(x.coords, x.spatial_shape, kernel)))
             .first;
    ++impl_->builds;
  }
  return it->second.second;
}

const Downsampled& IndexCache::Strided(const SparseTensor& x, const std::vector<int64_t>& kernel) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Impl::Key key{x.coords.unsafeGetTensorImpl(), kernel};
  auto it = impl_->strided.find(key);
  if (it == impl_->strided.end()) {
    detail::ProfileScope scope(detail::ProfilePart::kRulebook);
    Downsampled down;
    down.spatial_shape = StridedShape(x.spatial_shape, kernel);
    down.rulebook = StridedRulebook(x.coords, x.spatial_shape, kernel, down.coords);
    it = impl_->strided.emplace(key, std::make_pair(x.coords, std::move(down))).first;
    ++impl_->builds;
  }
  return it->second.second;
}

const Rulebook& IndexCache::Inverse(const SparseTensor& coarse,
                                    const SparseTensor& fine,
                                    const std::vector<int64_t>& kernel) {
  const Downsampled& down = Strided(fine, kernel);
  if (down.coords.unsafeGetTensorImpl() != coarse.coords.unsafeGetTensorImpl()) {
    throw ShapeError(
        "sparse inverse convolution: its input is not the output of the strided convolution "
        "(kernel " +
        c10::str(kernel) + ") of the given fine level; pair each inverse with the Down it undoes");
  }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Impl::Key key{fine.coords.unsafeGetTensorImpl(), kernel};
  auto it = impl_->inverse.find(key);
  if (it == impl_->inverse.end())
    it = impl_->inverse.emplace(key, down.rulebook.Transposed()).first;
  return it->second;
}

}  // namespace teflow::sparse
