#include "teflow/data/window_builder.hpp"

#include <algorithm>

#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {

void WindowOptions::Validate(OptionsCheck& c) const {
  c.Require(history_ >= 0, "history", history_, "history >= 0");
  c.Require(range_.empty() || range_.size() == 6, "range", "[" + std::to_string(range_.size()) + " values]",
            "range is empty or [xmin, ymin, zmin, xmax, ymax, zmax]");
  if (range_.size() == 6) {
    for (int a = 0; a < 3; ++a) {
      c.Require(range_[static_cast<std::size_t>(a)] < range_[static_cast<std::size_t>(a + 3)], "range",
                "[...]", "min < max on every axis");
    }
  }
}

std::vector<int64_t> TargetFrames(int64_t size, int64_t history) {
  std::vector<int64_t> targets;
  if (size < 2) return targets;
  for (int64_t t = std::min(history, size - 2); t <= size - 2; ++t) targets.push_back(t);
  return targets;
}

namespace {

std::string FrameName(const Scene& scene, int64_t index) {
  return "scene " + scene.name() + ", frame " + std::to_string(index);
}

void CheckFrame(const Frame& f, const std::string& what) {
  if (!f.points.defined() || f.points.dim() != 2 || f.points.size(1) != 3 ||
      f.points.scalar_type() != torch::kFloat32) {
    throw ShapeError(what + ": points must be [N, 3] float32, got " +
                     (f.points.defined() ? c10::str(f.points.sizes(), " ", f.points.scalar_type())
                                         : std::string("undefined")));
  }
  CheckRigid(f.pose, what + ": pose");
  auto check_mask = [&](const torch::Tensor& m, const char* name) {
    if (m.defined() && (m.dim() != 1 || m.size(0) != f.points.size(0))) {
      throw ShapeError(what + ": " + name + " must be [" + std::to_string(f.points.size(0)) + "], got " +
                       c10::str(m.sizes()));
    }
  };
  check_mask(f.ground_mask, "ground_mask");
  check_mask(f.dynamic, "dynamic");
  check_mask(f.cluster, "cluster");
}

// Rows of `points` (already in t+1's coordinates) to keep: finite, not ground, inside the range.
torch::Tensor KeptRows(const Frame& frame, const torch::Tensor& moved, const WindowOptions& o) {
  torch::Tensor keep = torch::isfinite(moved).all(1);
  if (o.remove_ground() && frame.ground_mask.defined()) keep &= frame.ground_mask.to(torch::kBool).logical_not();
  if (o.range().size() == 6) {
    const auto& r = o.range();
    for (int64_t a = 0; a < 3; ++a) {
      const torch::Tensor c = moved.select(1, a);
      keep &= (c >= r[static_cast<std::size_t>(a)]) & (c < r[static_cast<std::size_t>(a + 3)]);
    }
  }
  return torch::nonzero(keep).squeeze(1);
}

WindowFrame MakeWindowFrame(const Frame& frame, int offset, int64_t index, const torch::Tensor& transform,
                            const WindowOptions& o) {
  const torch::Tensor moved = transform.defined() ? TransformPoints(frame.points, transform) : frame.points;
  WindowFrame wf;
  wf.offset = offset;
  wf.frame_index = index;
  wf.point_index = KeptRows(frame, moved, o);
  wf.points = moved.index_select(0, wf.point_index);
  if (o.with_labels() && frame.dynamic.defined()) {
    wf.dynamic = frame.dynamic.to(torch::kBool).index_select(0, wf.point_index);
  }
  return wf;
}

}  // namespace

Window BuildWindow(const Scene& scene, int64_t t, const WindowOptions& options) {
  if (t < 0 || t + 1 >= scene.size()) {
    throw DataError(FrameName(scene, t) + ": a window needs frames t and t+1; the scene has " +
                    std::to_string(scene.size()) + " frames, so t must be in [0, " +
                    std::to_string(scene.size() - 2) + "]");
  }
  const Frame current = scene.Read(t);
  const Frame next = scene.Read(t + 1);
  CheckFrame(current, FrameName(scene, t));
  CheckFrame(next, FrameName(scene, t + 1));

  Window w;
  w.scene = scene.name();
  w.frame_index = t;
  w.source_points = current.size();
  const torch::Tensor to_next = RelativePose(current.pose, next.pose);
  const torch::Tensor moved = TransformPoints(current.points, to_next);
  w.point_index = KeptRows(current, moved, options);
  w.dropped_nonfinite = current.size() - torch::isfinite(current.points).all(1).sum().item<int64_t>();
  w.points = moved.index_select(0, w.point_index);
  w.original = current.points.index_select(0, w.point_index);
  w.pose_flow = w.points - w.original;
  if (options.with_labels()) {
    if (current.dynamic.defined()) w.dynamic = current.dynamic.to(torch::kBool).index_select(0, w.point_index);
    if (current.cluster.defined()) w.cluster = current.cluster.to(torch::kInt64).index_select(0, w.point_index);
  }

  w.frames.push_back(MakeWindowFrame(next, +1, t + 1, torch::Tensor(), options));
  // History clamps at the scene start, so early windows repeat frame 0: read and check each
  // distinct frame once (frame t is already in hand).
  int64_t last_index = t;
  Frame past = current;
  for (int64_t k = 1; k <= options.history(); ++k) {
    const int64_t index = std::max<int64_t>(0, t - k);
    if (index != last_index) {
      past = scene.Read(index);
      CheckFrame(past, FrameName(scene, index));
      last_index = index;
    }
    w.frames.push_back(MakeWindowFrame(past, -static_cast<int>(k), index, RelativePose(past.pose, next.pose),
                                       options));
  }
  return w;
}

}  // namespace teflow
