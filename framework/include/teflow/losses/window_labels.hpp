// teflow/losses/window_labels.hpp — the self-supervised label views the losses share.
//
// OpenSceneFlow's seflow_auto label of a frame-t point is its HDBSCAN cluster id shifted by one
// (k >= 1 -> k + 1) where DUFOMap marked it dynamic, 0 elsewhere; the losses use "label > 0"
// (dynamic and clustered) and "label == 0" (static, including dynamic points HDBSCAN called noise).
#pragma once

#include <torch/types.h>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// [N] bool: window.dynamic & (window.cluster > 0); all false when the window has no labels.
TEFLOW_API torch::Tensor DynamicClusterMask(const Window& window);

/// [M] bool: the dynamic label of another frame of the window (all false when it has none).
TEFLOW_API torch::Tensor FrameDynamicMask(const WindowFrame& frame);

/// [M] bool: another frame's dynamic label and a cluster (frame.cluster > 0), the released TeFlow
/// code's `seflow_auto > 0` for the other frames; all false when the frame has no dynamic label,
/// the plain dynamic label when it has no clusters.
TEFLOW_API torch::Tensor FrameDynamicClusterMask(const WindowFrame& frame);

/// The chamfer loss with NaN (no pair within the truncation) replaced by 0, as the losses count it.
TEFLOW_API torch::Tensor ZeroIfNan(const torch::Tensor& value);

}  // namespace teflow
