// teflow/train/window_cache.hpp — the training windows, built once and reused across
// epochs (issue 16 item 4: what a step does not need the prediction for is computed once).
//
// A training window before augmentation depends only on (scene, t, WindowOptions): the label
// sidecars are read before training and do not change during it. So the first time a sample is
// drawn its window is built (BuildWindow: reading frames t-h … t+1, ego-compensation, ground
// removal, the crop) and kept; every later draw takes a copy. A copy shares its tensors with the
// cached window, which is safe because nothing downstream writes into a window's tensors:
// AugmentWindow gives every field it changes a new tensor (teflow/train/augment.hpp), the backbone
// and the supervisor read them. The augmentation still runs on every draw, so a cached run draws
// exactly what an uncached one draws.
//
// Memory: windows are kept until `budget_bytes` (the sum of their tensors' bytes) is reached;
// a sample whose window does not fit is built on every draw, as without the cache. 0 = no cache.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// Bytes held by every defined tensor of `window` and of its frames.
TEFLOW_API int64_t WindowBytes(const Window& window);

class TEFLOW_API WindowCache {
 public:
  /// `samples`: how many distinct windows the run draws (indices 0 … samples-1).
  WindowCache(std::size_t samples, int64_t budget_bytes);

  /// The window of sample `i`: a copy of the cached one, or `build()`'s (kept when it fits).
  Window Get(std::size_t i, const std::function<Window()>& build);

  int64_t bytes() const { return bytes_; }       ///< held by the cached windows
  int64_t cached() const { return cached_; }     ///< windows held
  int64_t hits() const { return hits_; }         ///< draws served from the cache
  int64_t builds() const { return builds_; }     ///< draws that built their window
  bool full() const { return full_; }            ///< a window did not fit the budget
  bool on() const { return budget_bytes_ > 0; }  ///< false: every draw builds

 private:
  std::vector<std::optional<Window>> windows_;
  int64_t budget_bytes_ = 0;
  int64_t bytes_ = 0, cached_ = 0, hits_ = 0, builds_ = 0;
  bool full_ = false;
};

}  // namespace teflow
