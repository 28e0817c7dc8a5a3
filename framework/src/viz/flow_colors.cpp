// The Middlebury flow colour wheel (as flowpy/FastNSF/OpenSceneFlow use it).
#include "teflow/viz/flow_colors.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace teflow {

const std::vector<std::array<double, 3>>& FlowWheelColors() {
  static const std::vector<std::array<double, 3>> wheel = [] {
    std::vector<std::array<double, 3>> w;
    const int ry = 15, yg = 6, gc = 4, cb = 11, bm = 13, mr = 6;
    for (int i = 0; i < ry; ++i) w.push_back({255, 255.0 * i / ry, 0});
    for (int i = 0; i < yg; ++i) w.push_back({255 - 255.0 * i / yg, 255, 0});
    for (int i = 0; i < gc; ++i) w.push_back({0, 255, 255.0 * i / gc});
    for (int i = 0; i < cb; ++i) w.push_back({0, 255 - 255.0 * i / cb, 255});
    for (int i = 0; i < bm; ++i) w.push_back({255.0 * i / bm, 0, 255});
    for (int i = 0; i < mr; ++i) w.push_back({255, 0, 255 - 255.0 * i / mr});
    return w;
  }();
  return wheel;
}

Rgb FlowColor(double u, double v, double max_radius) {
  const auto& wheel = FlowWheelColors();
  const int n = static_cast<int>(wheel.size());
  const double radius = std::hypot(u, v) / std::max(max_radius, 1e-9);
  const double angle = std::atan2(-v, -u) / M_PI;  // (-1, 1]
  const double fk = (angle + 1.0) / 2.0 * (n - 1);
  const int k0 = static_cast<int>(std::floor(fk)) % n;
  const int k1 = (k0 + 1) % n;
  const double f = fk - std::floor(fk);
  std::array<double, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    double col = ((1 - f) * wheel[static_cast<std::size_t>(k0)][static_cast<std::size_t>(c)] +
                  f * wheel[static_cast<std::size_t>(k1)][static_cast<std::size_t>(c)]) /
                 255.0;
    col = radius <= 1.0 ? 1.0 - radius * (1.0 - col) : col * 0.75;  // small flow fades to white
    rgb[static_cast<std::size_t>(c)] = std::clamp(col, 0.0, 1.0) * 255.0;
  }
  return {static_cast<std::uint8_t>(rgb[0]),
          static_cast<std::uint8_t>(rgb[1]),
          static_cast<std::uint8_t>(rgb[2])};
}

void DrawFlowWheel(Image& image, int cx, int cy, int radius, double max_radius) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy > radius * radius) continue;
      const double u = max_radius * dx / radius,
                   v = -max_radius * dy / radius;  // image y points down
      image.Set(cx + dx, cy + dy, FlowColor(u, v, max_radius));
    }
  }
}

}  // namespace teflow
