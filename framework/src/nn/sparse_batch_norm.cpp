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

namespace {
// Whether the fused function can normalise `features` [N, C] (CPU, float32, 2-D; no synchronised
// statistics) with a residual of the same shape or none.
bool Fusable(const torch::Tensor& features,
             const torch::Tensor& residual,
             const torch::nn::BatchNorm1dImpl& bn,
             bool synchronised) {
  return FusedNormalisation() && !synchronised && features.device().is_cpu() &&
         features.scalar_type() == torch::kFloat && bn.weight.scalar_type() == torch::kFloat &&
         features.dim() == 2 &&
         (!residual.defined() ||
          (residual.sizes() == features.sizes() && residual.scalar_type() == torch::kFloat));
}
}  // namespace

torch::Tensor SparseBatchNormImpl::forward_relu(const torch::Tensor& features,
                                                const torch::Tensor& residual) {
  const bool synchronised = is_training() && !per_window_ && SyncBatchNormGroup() != nullptr;
  if (!Fusable(features, residual, *bn, synchronised) ||
      !(features.size(0) >= 2 || (!is_training() && features.size(0) > 0))) {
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
                            {features.size(0)},
                            is_training(),
                            o.momentum().value_or(0.1),
                            o.eps());
}

torch::Tensor SparseBatchNormImpl::forward_relu_segments(const torch::Tensor& features,
                                                         const std::vector<int64_t>& rows) {
  int64_t total = 0, trained = 0;
  for (int64_t n : rows) {
    TORCH_CHECK(n >= 0, "forward_relu_segments: a negative row count ", n);
    total += n;
    trained += is_training() && n >= 2 ? 1 : 0;
  }
  TORCH_CHECK(features.dim() == 2 && total == features.size(0),
              "forward_relu_segments: the row counts sum to ",
              total,
              " but features are ",
              features.sizes());
  TORCH_CHECK(per_window_ || !is_training() || SyncBatchNormGroup() == nullptr,
              "forward_relu_segments: a synchronised batch norm normalises one batch at a time");
  if (!Fusable(features, torch::Tensor(), *bn, /*synchronised=*/false) || total == 0) {
    std::vector<torch::Tensor> parts;
    int64_t first = 0;
    for (int64_t n : rows) {
      parts.push_back(forward_relu(features.narrow(0, first, n)));
      first += n;
    }
    return parts.empty() ? features : torch::cat(parts);
  }
  const auto& o = bn->options;
  bn->num_batches_tracked += trained;  // once per range that trains, as forward_relu does
  return FusedBatchNormRelu(features,
                            bn->weight,
                            bn->bias,
                            torch::Tensor(),
                            bn->running_mean,
                            bn->running_var,
                            rows,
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
