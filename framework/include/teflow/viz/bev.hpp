// teflow/viz/bev.hpp — bird's-eye PNGs of frames and windows, points coloured by flow.
#pragma once

#include <torch/types.h>

#include <string>

#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/viz/image.hpp"

namespace teflow {

struct TEFLOW_API BevOptions {
  TEFLOW_ARG(double, range) = 40.0;  ///< half width of the view (m)
  TEFLOW_ARG(double, metres_per_pixel) = 0.08;
  TEFLOW_ARG(double, max_flow) = 1.0;  ///< wheel radius (m per frame); 0 = the frame's maximum
  TEFLOW_ARG(double,
             static_threshold) = 0.08;  ///< |flow| at or below this draws grey (m per frame)
  TEFLOW_ARG(std::string, title) = "";
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, range, "half width of the view (m)");
    TEFLOW_FIELD(v, metres_per_pixel, "resolution");
    TEFLOW_FIELD(v, max_flow, "colour-wheel radius in m/frame (0 = per-frame maximum)");
    TEFLOW_FIELD(v, static_threshold, "flow at or below this is drawn grey");
    TEFLOW_FIELD(v, title, "text at the top");
  }
};

/// Render `points` [N, 3] float32 (sensor frame of the view, x right, y up in the image) coloured
/// by `flow` [N, 3] float32 residual flow (object motion: flow − pose flow); `ground` [N] bool
/// (may be undefined) draws light grey underneath; `overlay` [M, 3] (may be undefined) draws dark
/// grey first (e.g. frame t+1 under frame t). Adds the wheel legend, a 10 m scale bar and the
/// title.
TEFLOW_API Image RenderBev(const torch::Tensor& points,
                           const torch::Tensor& flow,
                           const torch::Tensor& ground,
                           const torch::Tensor& overlay,
                           const BevOptions& options);

/// Render `points` [N, 3] coloured by self-supervised labels: `dynamic` [N] (bool or uint8; may
/// be undefined) in red, or, where `cluster` [N] (int, may be undefined) is >= 1, in one colour per
/// cluster; other points dark grey, `ground` [N] light grey. Adds a legend with the dynamic share
/// and the cluster count, a 10 m scale bar and the title.
TEFLOW_API Image RenderBevLabels(const torch::Tensor& points,
                                 const torch::Tensor& dynamic,
                                 const torch::Tensor& cluster,
                                 const torch::Tensor& ground,
                                 const BevOptions& options);

}  // namespace teflow
