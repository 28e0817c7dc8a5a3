#include "teflow/train/augment.hpp"

#include <torch/torch.h>

#include "teflow/core/normal_noise.hpp"

namespace teflow {
namespace {

// [3] float32 sign per axis (-1 where the axis is mirrored).
torch::Tensor Signs(const AugmentDraw& d) {
  return torch::tensor({d.flip_x ? -1.0F : 1.0F, d.flip_y ? -1.0F : 1.0F, 1.0F}, torch::kFloat32);
}

// [N, 3] clipped Gaussian noise from `rng`: the draws of std::normal_distribution<double>
// (teflow/core/normal_noise.hpp). A generator with other draws was tried and taken out (runs
// trained with it scored worse, docs/experiments-history.md), so these stay the standard ones.
torch::Tensor Jitter(int64_t n, const AugmentSection& a, Mt19937_64& rng) {
  torch::Tensor noise = torch::empty({n, 3}, torch::kFloat32);
  FillClippedNormal(rng, a.jitter_sigma(), a.jitter_clip(), noise.data_ptr<float>(), n * 3);
  return noise;
}

torch::Tensor Points(const torch::Tensor& p,
                     const torch::Tensor& signs,
                     double height,
                     const torch::Tensor& noise) {
  if (!p.defined() || p.size(0) == 0) return p;
  torch::Tensor out = p.to(torch::kFloat32) * signs.to(p.device());
  if (height != 0)
    out = out + torch::tensor({0.0F, 0.0F, static_cast<float>(height)}, out.options());
  if (noise.defined()) out = out + noise.to(p.device());
  return out.to(p.scalar_type());
}

torch::Tensor Vectors(const torch::Tensor& v, const torch::Tensor& signs) {
  if (!v.defined() || v.size(0) == 0) return v;
  return (v.to(torch::kFloat32) * signs.to(v.device())).to(v.scalar_type());
}

}  // namespace

AugmentDraw AugmentWindow(Window& window, const AugmentSection& a, Mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  AugmentDraw d;
  if (unit(rng) < a.height_p())
    d.height =
        std::uniform_real_distribution<double>(a.height_range()[0], a.height_range()[1])(rng);
  d.flip_x = unit(rng) < a.flip_p();
  d.flip_y = unit(rng) < a.flip_p();
  const torch::Tensor signs = Signs(d);
  const bool jitter = a.jitter_sigma() > 0;
  const torch::Tensor noise =
      jitter && window.points.defined() ? Jitter(window.points.size(0), a, rng) : torch::Tensor();
  window.points = Points(window.points, signs, d.height, noise);
  window.original = Points(window.original, signs, d.height, noise);
  window.pose_flow = Vectors(window.pose_flow, signs);
  window.gt_flow = Vectors(window.gt_flow, signs);
  window.stored_flow = Vectors(window.stored_flow, signs);
  for (WindowFrame& f : window.frames) {
    const torch::Tensor n =
        jitter && f.points.defined() ? Jitter(f.points.size(0), a, rng) : torch::Tensor();
    f.points = Points(f.points, signs, d.height, n);
    f.gt_flow = Vectors(f.gt_flow, signs);
  }
  return d;
}

}  // namespace teflow
