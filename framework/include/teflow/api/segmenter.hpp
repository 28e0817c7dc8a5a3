// teflow/api/segmenter.hpp — the Segmenter plugin interface (registry kind "segmenter"): computes
// per-point self-supervised labels for every frame of a scene. Segmenters form the `labels.chain`
// of an experiment; each link sees the labels of the earlier ones (DUFOMap's dynamic mask feeds
// HDBSCAN's clustering).
//
// Label keys are OpenSceneFlow's h5 dataset names (reference/data-and-evaluation.md §2):
//   "dufo"        [N] uint8   1 = dynamic (DUFOMap), 0 = static; always 0 on ground points
//   "dufocluster" [N] int16   clusters of the dynamic points: 0 = not dynamic or noise, k >= 1
//   "cluster"     [N] int16   clusters of all non-ground points: 0 = ground or noise, k >= 1
// (The losses shift cluster ids k >= 1 to k + 1 when they read them, as OpenSceneFlow's
// autolabel does; files keep the convention above.) teflow/data/label_keys.hpp lists the keys
// OpenSceneFlow's training reads from scene files.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <torch/types.h>

#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"

namespace teflow {

/// The labels of one scene: for every frame (scene order) its label tensors by key.
struct TEFLOW_API SceneLabels {
  std::vector<std::map<std::string, torch::Tensor>> frames;

  explicit SceneLabels(int64_t frame_count = 0) : frames(static_cast<std::size_t>(frame_count)) {}
  /// The tensor `key` of frame `frame`; throws DataError naming both when absent.
  const torch::Tensor& At(int64_t frame, const std::string& key) const;
  bool Has(int64_t frame, const std::string& key) const;
};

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
