// teflow/train/augment.hpp — training-time augmentation of a window, after OpenSceneFlow's
// `train_aug` (reference data-and-evaluation.md, "Augmentation"), in its order:
//   1. RandomHeight: with probability height_p, h ~ U(height_range) is added to z of every point of
//      every frame (window.points, window.original, frames[].points). Flows are unchanged.
//   2. RandomFlip: x is mirrored with probability flip_p, and independently y: the coordinate is
//      negated in every point set and in every flow (pose_flow, gt_flow of the window and its
//      frames), so the window describes the mirrored world exactly.
//   3. RandomJitter: independent noise clip(N(0, jitter_sigma²), ±jitter_clip) added to each
//      coordinate of every point of every frame (frame t: the same noise on points and original);
//      ground-truth flows are not adjusted (as the reference).
// Differences from the reference: it shifts and flips the stored frames before ego-compensation;
// here the window is already in frame t+1's coordinates, so the shift is along t+1's z axis
// (identical when the poses have no roll or pitch) and the flip mirrors t+1's x or y axis (what the
// reference's flip of the points and the pose columns amounts to after compensation).
// Labels, clusters, indices and categories are untouched. Every changed field gets a new tensor: a
// cached window shared with other steps is never modified.
#pragma once

#include <cstdint>

#include "teflow/core/export.hpp"
#include "teflow/core/random_engine.hpp"
#include "teflow/data/batch.hpp"
#include "teflow/train/train_options.hpp"

namespace teflow {

/// What AugmentWindow drew (for logs and tests).
struct TEFLOW_API AugmentDraw {
  double height = 0;  ///< z shift applied (0 when not drawn)
  bool flip_x = false, flip_y = false;
};

/// Augments `window` in place (new tensors for every changed field); `rng` gives every draw,
/// including the jitter noise, so a seed reproduces the augmentation exactly (the draws are those
/// of std::mt19937_64 and <random>'s distributions seeded alike).
TEFLOW_API AugmentDraw AugmentWindow(Window& window,
                                     const AugmentSection& augment,
                                     Mt19937_64& rng);

}  // namespace teflow
