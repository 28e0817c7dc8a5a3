#include "teflow/nn/sparse_batch_norm.hpp"

#include <torch/torch.h>

#include "teflow/nn/sync_batch_norm.hpp"

namespace teflow::sparse {

SparseBatchNormImpl::SparseBatchNormImpl(int64_t channels,
                                         double eps,
                                         double momentum,
                                         bool per_window)
    : per_window_(per_window) {
  bn = register_module(
      "bn",
      torch::nn::BatchNorm1d(torch::nn::BatchNorm1dOptions(channels).eps(eps).momentum(momentum)));
}

torch::Tensor SparseBatchNormImpl::forward(const torch::Tensor& features) {
  if (is_training() && !per_window_) {
    if (ProcessGroup* group = SyncBatchNormGroup())
      return SyncBatchNormTrain(features, *bn, *group);
  }
  if (features.size(0) == 0) return features;
  if (is_training() && features.size(0) < 2) return NormaliseWithRunningStatistics(features, *bn);
  return bn->forward(features);
}

torch::Tensor NormaliseWithRunningStatistics(const torch::Tensor& features,
                                             torch::nn::BatchNorm1dImpl& bn) {
  const auto& o = bn.options;
  return torch::batch_norm(features,
                           bn.weight,
                           bn.bias,
                           bn.running_mean,
                           bn.running_var,
                           /*training=*/false,
                           o.momentum().value_or(0.1),
                           o.eps(),
                           /*cudnn_enabled=*/true);
}

}  // namespace teflow::sparse
