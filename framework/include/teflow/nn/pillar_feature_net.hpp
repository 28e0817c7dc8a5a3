// teflow/nn/pillar_feature_net.hpp — the point/voxel feature encoder shared by DeltaFlow and
// Flow4D (OpenSceneFlow's DynamicPillarFeatureNet with one layer, mode "avg"; reference §0.4).
//
// For one frame (points [N, 3] float32 in frame t+1's coordinates):
//   voxels      floor((p − min) / voxel_size), points outside the grid dropped;
//   9-d input   [x, y, z, p − mean of its voxel's points, p − its voxel's centre]
//               (centre = coord·voxel_size + min + voxel_size/2);
//   point feat  ReLU(BN(Linear(9 → C, no bias)))  with BN eps 1e-3, momentum 0.01, statistics over
//               this frame's kept points (the reference calls it per sample and frame);
//   voxel feat  the mean of its points' features.
// Linear weights are Xavier-uniform (the reference's weights_init).
//
// forward_frames encodes several frames in one pass (the backbones' whole batch: every window's
// frames): the frames are voxelised in parallel, their 9-d inputs go through one linear layer,
// one batch norm + ReLU with each frame's own statistics (the running statistics updated frame by
// frame in the order given) and one voxel mean. The values, running statistics and gradients are
// those of forward called once per frame in that order.
#pragma once

#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/voxel_grid.hpp"

namespace teflow::sparse {

struct TEFLOW_API EncodedFrame {
  torch::Tensor voxel_coords;    ///< [V, 3] int32 (x, y, z), first-appearance order
  torch::Tensor voxel_features;  ///< [V, C] float32, mean point feature per voxel
  torch::Tensor kept;            ///< [M] int64 rows of the input points inside the grid
  torch::Tensor kept_voxel;      ///< [M] int64 voxel row of each kept point
  torch::Tensor point_features;  ///< [M, C] float32 per kept point
};

class TEFLOW_API PillarFeatureNetImpl : public torch::nn::Module {
 public:
  PillarFeatureNetImpl(int64_t channels, VoxelGrid grid);
  /// points [N, 3] on any device (non-finite rows are dropped like out-of-grid ones).
  EncodedFrame forward(const torch::Tensor& points);
  /// Each frame [N_f, 3] encoded as forward would, in one pass (above); one result per frame.
  std::vector<EncodedFrame> forward_frames(const std::vector<torch::Tensor>& frames);
  const VoxelGrid& grid() const { return grid_; }
  torch::nn::Linear linear{nullptr};
  SparseBatchNorm norm{nullptr};  ///< BatchNorm1d that tolerates a single row

 private:
  VoxelGrid grid_;
};
TORCH_MODULE(PillarFeatureNet);

/// Linear(in → out) with the reference initialisation: Xavier-uniform weight, zero bias.
TEFLOW_API torch::nn::Linear XavierLinear(int64_t in, int64_t out, bool bias = true);

}  // namespace teflow::sparse
