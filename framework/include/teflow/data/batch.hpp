// teflow/data/batch.hpp — what models and supervisors consume: windows and batches.
//
// A Window is one training/evaluation sample for target frame t: every tensor is in frame t+1's
// coordinates (the reference convention), ground removed and cropped to the model's range.
// A Batch is a list of windows; samples are never padded (per-sample tensors, like the reference's
// List[Tensor]).
//
// This is the contract that the data layer (readers, window builder) fills. Fields not needed by a
// stage may be undefined tensors; a plugin states what it needs (e.g. SupervisorNeeds) and checks it.
#pragma once

#include <string>
#include <vector>

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

/// A frame of the window other than t.
struct TEFLOW_API WindowFrame {
  int offset = 0;             ///< frame index relative to t: +1 (next), -1, -2, ... (history)
  int64_t frame_index = 0;    ///< index in the scene (history clamps at the scene start)
  torch::Tensor points;       ///< [M, 3] float32, in frame t+1's coordinates
  torch::Tensor point_index;  ///< [M] int64: row of each point in the original frame
  torch::Tensor dynamic;      ///< [M] bool dynamic label (DUFOMap), or undefined
};

struct TEFLOW_API Window {
  std::string scene;          ///< scene name
  int64_t frame_index = 0;    ///< t, index of the target frame in the scene
  int64_t source_points = 0;  ///< points of frame t before ground removal and cropping
  int64_t dropped_nonfinite = 0;  ///< points of frame t dropped for NaN/Inf coordinates
  torch::Tensor points;       ///< [N, 3] float32: frame t's kept points, ego-compensated to t+1
  torch::Tensor original;     ///< [N, 3] float32: the same points in frame t's own coordinates
  torch::Tensor point_index;  ///< [N] int64: row of each kept point in frame t
  torch::Tensor pose_flow;  ///< [N, 3] float32: rigid ego-motion flow of those points
  torch::Tensor dynamic;    ///< [N] bool dynamic label, or undefined
  torch::Tensor cluster;    ///< [N] int64 cluster id (0 = none), or undefined
  std::vector<WindowFrame> frames;  ///< t+1 first, then history t-1, t-2, ...
};

struct TEFLOW_API Batch {
  std::vector<Window> windows;
  std::size_t size() const { return windows.size(); }
};

}  // namespace teflow
