// teflow/api/segmenter.hpp — the Segmenter plugin interface (registry kind "segmenter"): computes
// per-point self-supervised labels for every frame of a scene. Segmenters form the `labels.chain`
// of an experiment; each link sees the labels of the earlier ones (DUFOMap's dynamic mask feeds
// HDBSCAN's clustering).
//
// The labels travel in SceneLabels (teflow/data/scene_labels.hpp, with the keys and their dtypes).
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"
#include "teflow/data/scene_labels.hpp"

namespace teflow {

struct TEFLOW_API SegmenterContext {
  int threads = 0;  ///< worker threads; 0 = all cores
  /// Called after each unit of work (frames_done of frames_total, for progress with ETA).
  std::function<void(int64_t frames_done, int64_t frames_total)> progress;
};

class TEFLOW_API Segmenter {
 public:
  static constexpr const char* kKind = "segmenter";

  Segmenter() = default;
  virtual ~Segmenter();  // out of line in libteflow_core.so (key function)
  Segmenter(const Segmenter&) = delete;
  Segmenter& operator=(const Segmenter&) = delete;

  /// Label keys this segmenter reads from earlier links (e.g. {"dufo"}).
  virtual std::vector<std::string> Consumes() const = 0;
  /// Label keys it writes (e.g. {"dufocluster"}).
  virtual std::vector<std::string> Produces() const = 0;
  /// Labels every frame of `scene`: adds the Produces() keys to `labels` (which has one entry per
  /// frame and holds the Consumes() keys). Throws DataError naming the scene and frame on bad data.
  virtual void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) = 0;
};

}  // namespace teflow
