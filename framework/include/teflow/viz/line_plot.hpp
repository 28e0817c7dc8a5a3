// teflow/viz/line_plot.hpp — a line chart as a PNG-ready Image: axes with tick labels, a linear or
// log10 y axis, one polyline per series, a legend. Non-finite points (and non-positive ones on a
// log axis) break the line instead of being drawn.
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/viz/image.hpp"

namespace teflow {

struct TEFLOW_API PlotSeries {
  std::string name;
  std::vector<double> x, y;  ///< same length
  Rgb colour;
  bool markers = false;  ///< a square at every point (for short series such as one per epoch)
};

struct TEFLOW_API PlotOptions {
  TEFLOW_ARG(int, width) = 900;
  TEFLOW_ARG(int, height) = 420;
  TEFLOW_ARG(std::string, title) = "";
  TEFLOW_ARG(std::string, x_label) = "";
  TEFLOW_ARG(bool, log_y) = false;
};

/// The distinct colours series get by position.
TEFLOW_API Rgb SeriesColour(std::size_t index);

/// Draw the chart. An empty chart (no drawable point) shows its title and "no data".
TEFLOW_API Image RenderLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& options);

/// "Nice" tick values covering [lo, hi]: steps of 1, 2 or 5 × 10^k, about `count` of them.
TEFLOW_API std::vector<double> NiceTicks(double lo, double hi, int count = 5);

}  // namespace teflow
