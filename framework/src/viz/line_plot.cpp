#include "teflow/viz/line_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace teflow {
namespace {

std::string TickText(double v) {
  char text[32];
  const double a = std::fabs(v);
  if (v == 0) return "0";
  if (a >= 1e5 || a < 1e-3) {
    std::snprintf(text, sizeof text, "%.0e", v);
  } else {
    std::snprintf(text, sizeof text, "%g", v);
  }
  return text;
}

}  // namespace

Rgb SeriesColour(std::size_t index) {
  static const Rgb kColours[] = {{0, 0, 0},
                                 {31, 119, 180},
                                 {214, 39, 40},
                                 {44, 160, 44},
                                 {255, 127, 14},
                                 {148, 103, 189},
                                 {140, 86, 75},
                                 {227, 119, 194},
                                 {23, 190, 207},
                                 {127, 127, 127}};
  return kColours[index % (sizeof kColours / sizeof kColours[0])];
}

std::vector<double> NiceTicks(double lo, double hi, int count) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, count);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return ticks;
}

Image RenderLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  Image img(o.width(), o.height(), {255, 255, 255});
  img.DrawText(10, 8, o.title(), {0, 0, 0}, 2);
  // The legend sits in rows under the title, outside the plot area, so it never hides a curve.
  const int left = 80, right = o.width() - 20, bottom = o.height() - 46;
  std::vector<std::pair<int, int>> legend_at;  // top-left of each entry
  int lx = left, ly = 32;
  for (const PlotSeries& s : series) {
    const int width = 32 + 12 * static_cast<int>(s.name.size()) + 24;
    if (lx + width > right && lx > left) lx = left, ly += 20;
    legend_at.push_back({lx, ly});
    lx += width;
  }
  const int top = series.empty() ? 34 : ly + 28;
  const auto usable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!o.log_y() || y > 0);
  };
  const auto yv = [&](double y) { return o.log_y() ? std::log10(y) : y; };
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const PlotSeries& s : series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!usable(s.x[i], s.y[i])) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, yv(s.y[i])), y1 = std::max(y1, yv(s.y[i]));
    }
  if (!std::isfinite(x0)) {
    img.DrawText(left + 10, (top + bottom) / 2, "no data", {120, 120, 120}, 2);
    return img;
  }
  if (x1 == x0) x0 -= 0.5, x1 += 0.5;
  if (y1 == y0) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.04 * (y1 - y0);
  y0 -= pad, y1 += pad;
  if (o.log_y()) y0 = std::floor(y0 * 2) / 2, y1 = std::ceil(y1 * 2) / 2;  // half decades
  const auto px = [&](double x) {
    return left + static_cast<int>(std::lround((x - x0) / (x1 - x0) * (right - left)));
  };
  const auto py = [&](double y) {
    return bottom - static_cast<int>(std::lround((yv(y) - y0) / (y1 - y0) * (bottom - top)));
  };

  // Grid, ticks and labels.
  const Rgb grid{225, 225, 225}, ink{0, 0, 0};
  std::vector<double> yticks;
  if (o.log_y()) {
    for (double e = std::ceil(y0); e <= y1 + 1e-9; e += 1) yticks.push_back(std::pow(10.0, e));
    if (yticks.size() < 2)
      for (double e = std::ceil(y0 * 2) / 2; e <= y1 + 1e-9; e += 0.5)
        yticks.push_back(std::pow(10.0, e));
  } else {
    yticks = NiceTicks(y0, y1);
  }
  for (double t : yticks) {
    const int y = py(t);
    if (y < top || y > bottom) continue;
    img.DrawLine(left, y, right, y, grid);
    const std::string text = TickText(o.log_y() ? std::round(t * 1e6) / 1e6 : t);
    img.DrawText(left - 8 - 12 * static_cast<int>(text.size()), y - 7, text, ink, 2);
  }
  for (double t : NiceTicks(x0, x1, 6)) {
    const int x = px(t);
    if (x < left || x > right) continue;
    img.DrawLine(x, top, x, bottom, grid);
    const std::string text = TickText(t);
    img.DrawText(x - 6 * static_cast<int>(text.size()), bottom + 8, text, ink, 2);
  }
  img.DrawLine(left, top, left, bottom, ink, 2);
  img.DrawLine(left, bottom, right, bottom, ink, 2);
  if (!o.x_label().empty())
    img.DrawText((left + right) / 2 - 6 * static_cast<int>(o.x_label().size()),
                 bottom + 28,
                 o.x_label(),
                 ink,
                 2);

  // Series, then the legend (top right, one line each).
  for (const PlotSeries& s : series) {
    int last_x = 0, last_y = 0;
    bool have_last = false;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!usable(s.x[i], s.y[i])) {
        have_last = false;
        continue;
      }
      const int x = px(s.x[i]), y = py(s.y[i]);
      if (have_last) img.DrawLine(last_x, last_y, x, y, s.colour, 2);
      if (s.markers) img.FillRect(x - 3, y - 3, x + 4, y + 4, s.colour);
      last_x = x, last_y = y, have_last = true;
    }
  }
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto [x, y] = legend_at[k];
    img.FillRect(x, y + 5, x + 24, y + 9, series[k].colour);
    img.DrawText(x + 32, y, series[k].name, series[k].colour, 2);
  }
  return img;
}

}  // namespace teflow
