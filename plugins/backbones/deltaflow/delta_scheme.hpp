// plugins/backbones/deltaflow/delta_scheme.hpp — DeltaFlow's Δ scheme (reference
// networks-losses-training.md §1.2 step 2) for one sample:
//   Δ(v) = (1/T) Σ_{τ=0}^{T−1} decay^τ · (F_{t+1}(v) − F_τ(v))
// over the union U of the voxels of frame t+1 and of frames τ = 0 (t) … T−1 (t−T+1), a frame's
// feature being 0 where it has no voxel. Voxels whose Δ is exactly 0 stay active. DeltaFlow is its
// only user, so it lives beside the plugin (Flow4D stacks the frames in a 4-D tensor instead).
#pragma once

#include <torch/types.h>

#include <vector>

#include "teflow/nn/pillar_feature_net.hpp"

namespace teflow::sparse {

struct DeltaVoxels {
  torch::Tensor
      coords;  ///< [U, 3] int32 (x, y, z): t+1's voxels first, then new ones in frame order
  torch::Tensor features;  ///< [U, C] float32 Δ, differentiable in every frame's voxel features
  std::vector<torch::Tensor>
      frame_rows;  ///< per frame τ: [V_τ] int64 row in `coords` of its voxels
};

/// `next` = frame t+1, `frames` = t, t−1, … (τ = 0, 1, …), all encoded on one grid.
DeltaVoxels ComputeDelta(const EncodedFrame& next,
                         const std::vector<EncodedFrame>& frames,
                         double decay);

}  // namespace teflow::sparse
