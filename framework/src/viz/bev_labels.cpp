// Bird's-eye rendering of self-supervised labels: dynamic points and their clusters.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "teflow/core/error.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow {
namespace {

// Well-separated colours for cluster ids (golden-angle hue steps, full saturation).
Rgb ClusterColor(int64_t id) {
  const double h = std::fmod(static_cast<double>(id) * 137.508, 360.0) / 60.0;
  const double x = 1.0 - std::fabs(std::fmod(h, 2.0) - 1.0);
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0:
      r = 1, g = x;
      break;
    case 1:
      r = x, g = 1;
      break;
    case 2:
      g = 1, b = x;
      break;
    case 3:
      g = x, b = 1;
      break;
    case 4:
      r = x, b = 1;
      break;
    default:
      r = 1, b = x;
      break;
  }
  auto c = [](double v) { return static_cast<uint8_t>(std::lround(40 + 200 * v)); };
  return Rgb{c(r), c(g), c(b)};
}

}  // namespace

Image RenderBevLabels(const torch::Tensor& points,
                      const torch::Tensor& dynamic,
                      const torch::Tensor& cluster,
                      const torch::Tensor& ground,
                      const BevOptions& o) {
  if (!points.defined() || points.dim() != 2 || points.size(1) != 3)
    throw ShapeError("RenderBevLabels: points must be [N, 3]");
  const int64_t n = points.size(0);
  for (const torch::Tensor* t : {&dynamic, &cluster, &ground}) {
    if (t->defined() && (t->dim() != 1 || t->size(0) != n))
      throw ShapeError("RenderBevLabels: labels must be [N] like points");
  }
  const int size = static_cast<int>(std::lround(2 * o.range() / o.metres_per_pixel()));
  Image image(size, size + 110, Rgb{255, 255, 255});
  const torch::Tensor p = points.to(torch::kFloat32).contiguous();
  const auto pa = p.accessor<float, 2>();
  const torch::Tensor d =
      dynamic.defined() ? dynamic.to(torch::kBool).contiguous() : torch::zeros({n}, torch::kBool);
  const torch::Tensor c =
      cluster.defined() ? cluster.to(torch::kInt64).contiguous() : torch::zeros({n}, torch::kInt64);
  const torch::Tensor g =
      ground.defined() ? ground.to(torch::kBool).contiguous() : torch::zeros({n}, torch::kBool);
  const auto da = d.accessor<bool, 1>();
  const auto ca = c.accessor<int64_t, 1>();
  const auto ga = g.accessor<bool, 1>();
  for (int pass = 0; pass < 2; ++pass) {  // static first, labelled points on top
    for (int64_t i = 0; i < n; ++i) {
      const int px = static_cast<int>(std::floor((pa[i][0] + o.range()) / o.metres_per_pixel()));
      const int py = static_cast<int>(std::floor((o.range() - pa[i][1]) / o.metres_per_pixel()));
      if (!std::isfinite(pa[i][0]) || px < 0 || py < 0 || px >= size || py >= size) continue;
      const bool marked = da[i] || ca[i] > 0;
      if (pass == 0 && !marked) {
        const int half = ga[i] ? 0 : 1;
        image.FillRect(px - half,
                       py - half,
                       px + half + 1,
                       py + half + 1,
                       ga[i] ? Rgb{200, 200, 200} : Rgb{80, 80, 80});
      }
      if (pass == 1 && marked) {
        image.FillRect(
            px - 2, py - 2, px + 3, py + 3, ca[i] > 0 ? ClusterColor(ca[i]) : Rgb{230, 30, 30});
      }
    }
  }
  const int ex = static_cast<int>(std::lround(o.range() / o.metres_per_pixel()));
  image.FillRect(ex - 4, ex - 2, ex + 5, ex + 3, Rgb{0, 0, 0});
  image.FillRect(0, size, size, size + 1, Rgb{0, 0, 0});
  const double share = n > 0 ? 100.0 * d.to(torch::kDouble).mean().item<double>() : 0.0;
  const int64_t clusters = n > 0 ? c.max().item<int64_t>() : 0;
  char text[160];
  std::snprintf(text,
                sizeof text,
                "red: dynamic (%.2f %% of points), colours: %lld clusters",
                share,
                static_cast<long long>(std::max<int64_t>(0, clusters)));
  image.DrawText(15, size + 14, text, Rgb{0, 0, 0}, 2);
  image.DrawText(15, size + 36, "dark grey: static, light grey: ground", Rgb{0, 0, 0}, 2);
  const int bar = static_cast<int>(std::lround(10.0 / o.metres_per_pixel()));
  image.FillRect(15, size + 72, 15 + bar, size + 78, Rgb{0, 0, 0});
  image.DrawText(25 + bar, size + 68, "10 m", Rgb{0, 0, 0}, 2);
  if (!o.title().empty()) image.DrawText(8, 8, o.title(), Rgb{0, 0, 0}, 2);
  return image;
}

}  // namespace teflow
