// teflow/nn/point_head.hpp — OpenSceneFlow's Point_head (DeltaFlow and Flow4D, reference §1.2
// step 4): per kept frame-t point, [voxel feature of its voxel (V); its PFN feature (P)] →
// Linear(V+P → V+P) → BatchNorm1d(V+P) → ReLU → Linear(V+P → 3) = residual flow [M, 3].
// Call it once per sample: the BN statistics are per sample, as in the reference.
#pragma once

#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"
#include "teflow/nn/pillar_feature_net.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"

namespace teflow::sparse {

class TEFLOW_API PointHeadImpl : public torch::nn::Module {
 public:
  PointHeadImpl(int64_t voxel_channels, int64_t point_channels);
  /// voxel_features [M, V], point_features [M, P] → [M, 3].
  torch::Tensor forward(const torch::Tensor& voxel_features, const torch::Tensor& point_features);
  /// The backbone output per window: [N_s, 3] zeros for `batch.windows[s]`, with the head's
  /// residual at the kept frame-t points `targets[s].kept`, whose voxel features are
  /// `features.index_select(0, rows[s])`. `features` undefined (no active site in the batch)
  /// gives zeros everywhere. On the head's device.
  std::vector<torch::Tensor> Residuals(const torch::Tensor& features,
                                       const std::vector<EncodedFrame>& targets,
                                       const std::vector<torch::Tensor>& rows,
                                       const Batch& batch);
  torch::nn::Linear hidden{nullptr}, output{nullptr};
  SparseBatchNorm norm{nullptr};  ///< BatchNorm1d that tolerates a single row
};
TORCH_MODULE(PointHead);

}  // namespace teflow::sparse
