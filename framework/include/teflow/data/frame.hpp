// teflow/data/frame.hpp — one LiDAR sweep with its pose, ground mask, ground truth and labels.
//
// Per-point tensors share the point order of `points` for the frame's whole life and live on the
// CPU. Optional tensors are undefined (`!t.defined()`) when the source has no such data.
#pragma once

#include <torch/types.h>

#include <map>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API Frame {
  std::string scene;         ///< scene / log id
  std::string key;           ///< frame key: the h5 group name (timestamp string) or the file stem
  double timestamp_s = 0.0;  ///< seconds (scene-relative or absolute, as the source gives)

  torch::Tensor points;       ///< [N, 3] float32, sensor frame, metres
  torch::Tensor pose;         ///< [4, 4] float64, sensor/ego -> world
  torch::Tensor ground_mask;  ///< [N] bool, true = ground (undefined: unknown)

  // Ground truth (OpenSceneFlow keys; undefined when absent).
  torch::Tensor flow;           ///< [N, 3] float32 absolute flow t -> t+1, metres per frame
  torch::Tensor flow_is_valid;  ///< [N] bool
  torch::Tensor flow_category;  ///< [N] uint8, AV2 category index (0 = background)
  torch::Tensor instance_id;    ///< [N] int16, 0 = no object
  torch::Tensor eval_mask;      ///< [N] bool

  torch::Tensor ego_motion;  ///< [4, 4] float64, frame t -> t+1 (pose1⁻¹ · pose0), with GT

  // Sensor details (undefined when absent).
  torch::Tensor lidar_id;  ///< [N] uint8, which lidar of a multi-lidar rig (AV2: 1 up, 2 down)
  torch::Tensor lidar_dt;  ///< [N] float32, seconds relative to the sweep timestamp

  // Self-supervised labels (undefined until the label stage ran).
  torch::Tensor dynamic;  ///< [N] bool, DUFOMap dynamic (h5 key "dufo", uint8 0/1)
  torch::Tensor cluster;  ///< [N] int16, clusters of the dynamic points (h5 key "dufocluster"),
                          ///< 0 = none or noise, k >= 1 = cluster

  /// Every other per-frame dataset as stored (e.g. predictions "<method>" [N, 3] float32, the
  /// all-point HDBSCAN "cluster" int16), keyed by its h5 name.
  std::map<std::string, torch::Tensor> extra;
  /// On-disk dtype of the keys read from a file, so writing back reproduces it (e.g. a uint8
  /// ground_mask or a float32 pose). Keys without an entry use the canonical OpenSceneFlow dtype.
  std::map<std::string, torch::ScalarType> stored_dtype;

  int64_t size() const { return points.defined() ? points.size(0) : 0; }
};

}  // namespace teflow
