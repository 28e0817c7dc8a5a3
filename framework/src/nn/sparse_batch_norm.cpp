#include "teflow/nn/sparse_batch_norm.hpp"

#include <torch/torch.h>

#include <atomic>
#include <cstdlib>
#include <string>

#include "batch_norm_relu.hpp"
#include "teflow/nn/sync_batch_norm.hpp"

namespace teflow::sparse {
namespace {
// TEFLOW_FUSED_BN=0 starts with the separate ops (to compare); anything else or unset: fused.
std::atomic<bool> g_fused{[] {
  const char* env = std::getenv("TEFLOW_FUSED_BN");
  return env == nullptr || std::string(env) != "0";
}()};
}  // namespace

void SetFusedNormalisation(bool on) { g_fused.store(on); }
bool FusedNormalisation() { return g_fused.load(std::memory_order_relaxed); }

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

torch::Tensor SparseBatchNormImpl::forward_relu(const torch::Tensor& features,
                                                const torch::Tensor& residual) {
  const bool synchronised = is_training() && !per_window_ && SyncBatchNormGroup() != nullptr;
  const bool fusable =
      FusedNormalisation() && !synchronised && features.device().is_cpu() &&
      features.scalar_type() == torch::kFloat && bn->weight.scalar_type() == torch::kFloat &&
      features.dim() == 2 && (features.size(0) >= 2 || (!is_training() && features.size(0) > 0)) &&
      (!residual.defined() ||
       (residual.sizes() == features.sizes() && residual.scalar_type() == torch::kFloat));
  if (!fusable) {
    torch::Tensor y = forward(features);
    if (residual.defined()) y = y + residual;
    return torch::relu(y);
  }
  const auto& o = bn->options;
  if (is_training()) bn->num_batches_tracked += 1;  // as BatchNorm1d's forward does
  return FusedBatchNormRelu(features,
                            bn->weight,
                            bn->bias,
                            residual,
                            bn->running_mean,
                            bn->running_var,
                            is_training(),
                            o.momentum().value_or(0.1),
                            o.eps());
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
