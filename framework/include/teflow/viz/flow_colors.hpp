// teflow/viz/flow_colors.hpp — the scene-flow colour wheel of the field (Middlebury / flowpy):
// hue = direction of the XY flow, saturation = its length relative to `max_radius`; lengths beyond
// the radius are darkened. Segments R→Y→G→C→B→M with 15, 6, 4, 11, 13, 6 steps.
#pragma once

#include <array>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/viz/image.hpp"

namespace teflow {

/// The wheel's 55 colours (0..255, R→Y→G→C→B→M), which FlowColor interpolates between; the
/// browser viewer (viewer/web/viewer.js) reads them from its manifest and interpolates alike.
TEFLOW_API const std::vector<std::array<double, 3>>& FlowWheelColors();

/// Colour of the planar flow (u, v) for the wheel of radius `max_radius` (m per frame).
TEFLOW_API Rgb FlowColor(double u, double v, double max_radius);

/// Draws the wheel as a legend disc of `radius` pixels centred at (cx, cy): the direction of a
/// pixel from the centre is the flow direction (x right = +x of the cloud, up = +y), the distance
/// its length up to `max_radius`.
TEFLOW_API void DrawFlowWheel(Image& image, int cx, int cy, int radius, double max_radius);

}  // namespace teflow
