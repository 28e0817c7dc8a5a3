// teflow/data/frame.hpp — one LiDAR sweep with its pose, ground mask, ground truth and labels.
//
// Per-point tensors share the point order of `points` for the frame's whole life and live on the
// CPU. Optional tensors are undefined (`!t.defined()`) when the source has no such data.
#pragma once

#include <string>

#include <torch/types.h>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API Frame {
  std::string scene;          ///< scene / log id
  std::string key;            ///< frame key: the h5 group name (timestamp string) or the file stem
  double timestamp_s = 0.0;   ///< seconds (scene-relative or absolute, as the source gives)

  torch::Tensor points;       ///< [N, 3] float32, sensor frame, metres
  torch::Tensor pose;         ///< [4, 4] float64, sensor/ego -> world
  torch::Tensor ground_mask;  ///< [N] bool, true = ground (undefined: unknown)

  // Ground truth (OpenSceneFlow keys; undefined when absent).
  torch::Tensor flow;           ///< [N, 3] float32 absolute flow t -> t+1, metres per frame
  torch::Tensor flow_is_valid;  ///< [N] bool
  torch::Tensor flow_category;  ///< [N] uint8, AV2 category index (0 = background)
  torch::Tensor instance_id;    ///< [N] int16, 0 = no object
  torch::Tensor eval_mask;      ///< [N] bool

  // Self-supervised labels (undefined until the label stage ran).
  torch::Tensor dynamic;  ///< [N] bool, DUFOMap dynamic
  torch::Tensor cluster;  ///< [N] int16, 0 = none, k >= 1 = cluster id

  int64_t size() const { return points.defined() ? points.size(0) : 0; }
};

}  // namespace teflow
