// teflow/nn/sparse_batch_norm.hpp — batch norm over the active sites of a sparse tensor:
// BatchNorm1d on features [N, C], statistics over all N rows of the batch (reference MinkUNet
// BN: eps 1e-5, momentum 0.1 by default). A level with fewer than two sites in training (tiny
// grids at the deepest level) is normalised with the running statistics and leaves them
// unchanged instead of failing; an empty level passes through.
//
// Data-parallel (inside a SyncBatchNormScope, `train.sync_batch_norm`): a batch-wide layer
// (per_window false: MinkUNet's and Flow4D's, which see every window of the rank's batch at once)
// trains with the statistics of all ranks' sites (teflow/nn/sync_batch_norm.hpp). A per-window
// layer (the pillar encoder's and the point head's, called once per window and frame) is left
// alone: one window lives on one rank, so its statistics are already those of one process.
#pragma once

#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/nn/sparse_tensor.hpp"

namespace teflow::sparse {

class TEFLOW_API SparseBatchNormImpl : public torch::nn::Module {
 public:
  explicit SparseBatchNormImpl(int64_t channels,
                               double eps = 1e-5,
                               double momentum = 0.1,
                               bool per_window = false);
  torch::Tensor forward(const torch::Tensor& features);
  SparseTensor forward(const SparseTensor& x) { return x.Replace(forward(x.features)); }
  /// relu(forward(features) + residual) (residual [N, C] or undefined): on the CPU in float32 one
  /// fused function (one statistics pass and one normalise pass, two passes backward; the same
  /// values, running statistics and gradients as the separate ops); synchronised layers and
  /// other devices run the separate ops.
  torch::Tensor forward_relu(const torch::Tensor& features,
                             const torch::Tensor& residual = torch::Tensor());
  SparseTensor forward_relu(const SparseTensor& x) { return x.Replace(forward_relu(x.features)); }
  /// relu(BN(rows)) of consecutive row ranges (`rows`: their counts, summing to features.size(0)),
  /// each range with its own statistics, in order: the same values, running statistics and
  /// gradients as forward_relu called once per range in turn (the pillar encoder's frames, one
  /// call for all of them). Not for a synchronised layer (per_window only).
  torch::Tensor forward_relu_segments(const torch::Tensor& features,
                                      const std::vector<int64_t>& rows);
  bool per_window() const { return per_window_; }
  torch::nn::BatchNorm1d bn{nullptr};

 private:
  bool per_window_;
};
TORCH_MODULE(SparseBatchNorm);

/// Whether forward_relu fuses on the CPU (default true, or false with TEFLOW_FUSED_BN=0; false
/// runs the separate LibTorch ops, to compare). Process-wide.
TEFLOW_API void SetFusedNormalisation(bool on);
TEFLOW_API bool FusedNormalisation();

/// features [N, C] normalised with bn's running statistics, which stay unchanged (the fallback for
/// fewer than two sites in training, with or without synchronisation).
TEFLOW_API torch::Tensor NormaliseWithRunningStatistics(const torch::Tensor& features,
                                                        torch::nn::BatchNorm1dImpl& bn);

}  // namespace teflow::sparse
