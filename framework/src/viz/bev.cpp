// Bird's-eye rendering of a frame: ground, static and moving points, legend and scale bar.
#include "teflow/viz/bev.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "teflow/core/error.hpp"
#include "teflow/viz/flow_colors.hpp"

namespace teflow {

Image RenderBev(const torch::Tensor& points,
                const torch::Tensor& flow,
                const torch::Tensor& ground,
                const torch::Tensor& overlay,
                const BevOptions& o) {
  if (!points.defined() || points.dim() != 2 || points.size(1) != 3)
    throw ShapeError("RenderBev: points must be [N, 3]");
  if (flow.defined() && flow.sizes() != points.sizes())
    throw ShapeError("RenderBev: flow must be [N, 3] like points");
  const int size = static_cast<int>(std::lround(2 * o.range() / o.metres_per_pixel()));
  Image image(size, size + 110, Rgb{255, 255, 255});
  auto pixel = [&](float x, float y, int& px, int& py) {
    px = static_cast<int>(std::floor((x + o.range()) / o.metres_per_pixel()));
    py = static_cast<int>(std::floor((o.range() - y) / o.metres_per_pixel()));
    return px >= 0 && py >= 0 && px < size && py < size;
  };
  auto dot = [&](int px, int py, int half, Rgb c) {
    image.FillRect(px - half, py - half, px + half + 1, py + half + 1, c);
  };

  if (overlay.defined()) {
    const torch::Tensor over = overlay.contiguous();
    const auto a = over.accessor<float, 2>();
    int px, py;
    for (int64_t i = 0; i < overlay.size(0); ++i)
      if (pixel(a[i][0], a[i][1], px, py)) dot(px, py, 0, Rgb{185, 195, 235});
  }
  const torch::Tensor p = points.contiguous();
  const auto pa = p.accessor<float, 2>();
  const torch::Tensor g = ground.defined() ? ground.to(torch::kBool).contiguous()
                                           : torch::zeros({p.size(0)}, torch::kBool);
  const auto ga = g.accessor<bool, 1>();
  torch::Tensor f = flow.defined() ? flow.contiguous() : torch::zeros_like(p);
  const auto fa = f.accessor<float, 2>();
  double radius = o.max_flow();
  if (radius <= 0) radius = std::max(1e-3, f.slice(1, 0, 2).norm(2, 1).max().item<double>());
  // Pass 1: ground and static points; pass 2: moving points on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (int64_t i = 0; i < p.size(0); ++i) {
      int px, py;
      if (!std::isfinite(pa[i][0]) || !pixel(pa[i][0], pa[i][1], px, py)) continue;
      const double speed = std::sqrt(double(fa[i][0]) * fa[i][0] + double(fa[i][1]) * fa[i][1] +
                                     double(fa[i][2]) * fa[i][2]);
      const bool moving = !ga[i] && speed > o.static_threshold();
      if (pass == 0 && !moving)
        dot(px, py, ga[i] ? 0 : 1, ga[i] ? Rgb{200, 200, 200} : Rgb{80, 80, 80});
      if (pass == 1 && moving) dot(px, py, 2, FlowColor(fa[i][0], fa[i][1], radius));
    }
  }
  // Ego marker, legend (wheel + scale bar) and title.
  int ex, ey;
  if (pixel(0.f, 0.f, ex, ey)) {
    image.FillRect(ex - 4, ey - 2, ex + 5, ey + 3, Rgb{0, 0, 0});
  }
  image.FillRect(0, size, size, size + 1, Rgb{0, 0, 0});
  DrawFlowWheel(image, 55, size + 55, 45, radius);
  char text[128];
  std::snprintf(
      text, sizeof text, "colour: flow direction, saturation: speed up to %.2f m/frame", radius);
  image.DrawText(115, size + 14, text, Rgb{0, 0, 0}, 2);
  image.DrawText(115,
                 size + 36,
                 "dark grey: static, light grey: ground, pale blue: frame t+1",
                 Rgb{0, 0, 0},
                 2);
  const int bar = static_cast<int>(std::lround(10.0 / o.metres_per_pixel()));
  image.FillRect(115, size + 72, 115 + bar, size + 78, Rgb{0, 0, 0});
  image.DrawText(125 + bar, size + 68, "10 m", Rgb{0, 0, 0}, 2);
  if (!o.title().empty()) image.DrawText(8, 8, o.title(), Rgb{0, 0, 0}, 2);
  return image;
}

}  // namespace teflow
