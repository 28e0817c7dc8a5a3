#include "teflow/nn/sync_batch_norm.hpp"

#include <torch/torch.h>

#include <cstdint>

#include "teflow/nn/sparse_batch_norm.hpp"

namespace teflow::sparse {
namespace {

thread_local ProcessGroup* current_group = nullptr;

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// y = (x − μ)·invstd·weight + bias with μ and invstd of every rank (inputs, no gradient of their
// own: the backward below carries the statistics' part of the gradient).
struct SyncBatchNormFunction : torch::autograd::Function<SyncBatchNormFunction> {
  static torch::Tensor forward(AutogradContext* ctx,
                               const torch::Tensor& x,
                               const torch::Tensor& weight,
                               const torch::Tensor& bias,
                               const torch::Tensor& mean,
                               const torch::Tensor& invstd,
                               double count,
                               int64_t group_address) {
    ctx->save_for_backward({x, weight, mean, invstd});
    ctx->saved_data["count"] = count;
    ctx->saved_data["group"] = group_address;
    return (x - mean) * (invstd * weight) + bias;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &weight = saved[1], &mean = saved[2], &invstd = saved[3];
    const double count = ctx->saved_data["count"].toDouble();
    auto* group = reinterpret_cast<ProcessGroup*>(
        static_cast<std::intptr_t>(ctx->saved_data["group"].toInt()));
    const int64_t c = mean.size(0);
    const torch::Tensor dy = grad_outputs[0].defined() ? grad_outputs[0] : torch::zeros_like(x);
    const torch::Tensor xhat = (x - mean) * invstd;
    const torch::Tensor dy64 = dy.to(torch::kFloat64);
    const torch::Tensor local = torch::cat({dy64.sum(0), (dy64 * xhat.to(torch::kFloat64)).sum(0)});
    std::vector<torch::Tensor> sums{local.clone()};
    group->AllReduceSum(sums);
    const torch::Tensor mean_dy = (sums[0].slice(0, 0, c) / count).to(x.scalar_type());
    const torch::Tensor mean_dy_xhat = (sums[0].slice(0, c, 2 * c) / count).to(x.scalar_type());
    const torch::Tensor dx = (weight * invstd) * (dy - mean_dy - xhat * mean_dy_xhat);
    const torch::Tensor dweight = local.slice(0, c, 2 * c).to(x.scalar_type());
    const torch::Tensor dbias = local.slice(0, 0, c).to(x.scalar_type());
    return {dx, dweight, dbias, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

SyncBatchNormScope::SyncBatchNormScope(ProcessGroup* group) : enclosing_(current_group) {
  current_group = group;
}

SyncBatchNormScope::~SyncBatchNormScope() { current_group = enclosing_; }

ProcessGroup* SyncBatchNormGroup() { return current_group; }

torch::Tensor SyncBatchNormTrain(const torch::Tensor& features,
                                 torch::nn::BatchNorm1dImpl& bn,
                                 ProcessGroup& group) {
  TORCH_CHECK(
      features.dim() == 2, "SyncBatchNormTrain: features must be [N, C], got ", features.sizes());
  const int64_t c = features.size(1);
  const auto& o = bn.options;
  torch::Tensor mean, invstd;
  double count = 0;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor x64 = features.detach().to(torch::kFloat64);
    std::vector<torch::Tensor> stats{
        torch::cat({x64.sum(0),
                    (x64 * x64).sum(0),
                    torch::full({1}, static_cast<double>(features.size(0)), x64.options())})};
    group.AllReduceSum(stats);
    count = stats[0][2 * c].item<double>();
    if (count < 2)
      return NormaliseWithRunningStatistics(features, bn);  // the same count on every rank
    const torch::Tensor mean64 = stats[0].slice(0, 0, c) / count;
    const torch::Tensor var64 =
        (stats[0].slice(0, c, 2 * c) / count - mean64 * mean64).clamp_min(0);
    mean = mean64.to(features.scalar_type());
    invstd = (var64 + o.eps()).rsqrt().to(features.scalar_type());
    if (o.track_running_stats()) {
      bn.num_batches_tracked.add_(1);
      const double momentum =
          o.momentum().has_value() ? *o.momentum() : 1.0 / bn.num_batches_tracked.item<double>();
      bn.running_mean.mul_(1 - momentum).add_(mean64.to(bn.running_mean.scalar_type()) * momentum);
      bn.running_var.mul_(1 - momentum)
          .add_((var64 * (count / (count - 1))).to(bn.running_var.scalar_type()) * momentum);
    }
  }
  const torch::Tensor weight =
      bn.weight.defined() ? bn.weight : torch::ones({c}, features.options());
  const torch::Tensor bias = bn.bias.defined() ? bn.bias : torch::zeros({c}, features.options());
  return SyncBatchNormFunction::apply(
      features,
      weight,
      bias,
      mean,
      invstd,
      count,
      static_cast<int64_t>(reinterpret_cast<std::intptr_t>(&group)));
}

}  // namespace teflow::sparse
