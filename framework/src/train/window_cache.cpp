#include "teflow/train/window_cache.hpp"

namespace teflow {
namespace {

int64_t Bytes(const torch::Tensor& t) { return t.defined() ? static_cast<int64_t>(t.nbytes()) : 0; }

}  // namespace

int64_t WindowBytes(const Window& w) {
  int64_t bytes = Bytes(w.points) + Bytes(w.original) + Bytes(w.point_index) + Bytes(w.pose_flow) +
                  Bytes(w.dynamic) + Bytes(w.cluster) + Bytes(w.stored_flow) + Bytes(w.gt_flow) +
                  Bytes(w.gt_valid) + Bytes(w.gt_category) + Bytes(w.gt_instance);
  for (const WindowFrame& f : w.frames) {
    bytes += Bytes(f.points) + Bytes(f.point_index) + Bytes(f.dynamic) + Bytes(f.cluster) +
             Bytes(f.gt_flow) + Bytes(f.gt_valid) + Bytes(f.gt_category) + Bytes(f.gt_instance);
  }
  return bytes;
}

WindowCache::WindowCache(std::size_t samples, int64_t budget_bytes)
    : windows_(budget_bytes > 0 ? samples : 0), budget_bytes_(budget_bytes) {}

Window WindowCache::Get(std::size_t i, const std::function<Window()>& build) {
  if (i < windows_.size() && windows_[i].has_value()) {
    ++hits_;
    return *windows_[i];
  }
  ++builds_;
  Window window = build();
  if (i >= windows_.size()) return window;  // no cache
  const int64_t bytes = WindowBytes(window);
  if (bytes_ + bytes > budget_bytes_) {
    full_ = true;
    return window;
  }
  bytes_ += bytes;
  ++cached_;
  windows_[i] = window;
  return window;
}

}  // namespace teflow
