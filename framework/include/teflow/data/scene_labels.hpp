// teflow/data/scene_labels.hpp — the per-point self-supervision labels of one scene, as the label
// chain (teflow/api/segmenter.hpp) writes them and windows read them
// (teflow/data/labelled_scene.hpp).
//
// Label keys are OpenSceneFlow's h5 dataset names (reference/data-and-evaluation.md §2):
//   "dufo"          [N] uint8   1 = dynamic (DUFOMap), 0 = static; always 0 on ground points
//   "dufocluster"   [N] int16   clusters of the dynamic points: 0 = not dynamic or noise, k >= 1
//   "cluster"       [N] int16   clusters of all non-ground points: 0 = ground or noise, k >= 1
//   "nnd"           [N] uint8   1 = NN distance to frame t+1 in [0.14, 4.4) m (segmenter/nnd)
//   "seflowpp_auto" [N] int16   SeFlow++'s moving clusters: 0 = static or noise, k >= 1
//                               (segmenter/seflowpp_auto; windows prefer it to dufo/dufocluster)
// (The losses shift cluster ids k >= 1 to k + 1 when they read them, as OpenSceneFlow's
// autolabel does; files keep the convention above.) teflow/data/label_keys.hpp lists the keys
// OpenSceneFlow's training reads from scene files.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// The labels of one scene: for every frame (scene order) its label tensors by key.
struct TEFLOW_API SceneLabels {
  std::vector<std::map<std::string, torch::Tensor>> frames;

  explicit SceneLabels(int64_t frame_count = 0) : frames(static_cast<std::size_t>(frame_count)) {}
  /// The tensor `key` of frame `frame`; throws DataError naming both when absent.
  const torch::Tensor& At(int64_t frame, const std::string& key) const;
  bool Has(int64_t frame, const std::string& key) const;
};

}  // namespace teflow
