#include "fused_adam.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

// One parameter's update: its tensors' data and the step's scalars, in float.
struct Update {
  float* p;
  const float* g;
  float* m;
  float* v;
  int64_t size;
  float beta1, one_minus_beta1, beta2, one_minus_beta2, sqrt_correction2, eps, minus_step_size;
};

void Apply(const Update& u, int64_t begin, int64_t end) {
  for (int64_t i = begin; i < end; ++i) {
    const float g = u.g[i];
    const float m = u.m[i] * u.beta1 + u.one_minus_beta1 * g;
    const float v = u.v[i] * u.beta2 + u.one_minus_beta2 * g * g;
    u.m[i] = m;
    u.v[i] = v;
    const float denom = std::sqrt(v) / u.sqrt_correction2 + u.eps;
    u.p[i] = u.p[i] + u.minus_step_size * m / denom;
  }
}

bool Fusable(const torch::Tensor& t) {
  return t.defined() && t.device().is_cpu() && t.scalar_type() == torch::kFloat32 &&
         t.is_contiguous() && !t.is_sparse();
}

}  // namespace

torch::Tensor FusedAdam::step(LossClosure closure) {
  for (const auto& group : param_groups_) {
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    if (o.amsgrad() || o.weight_decay() != 0) return torch::optim::Adam::step(std::move(closure));
    for (const torch::Tensor& p : group.params()) {
      if (!p.grad().defined()) continue;
      const auto found = state_.find(c10::guts::to_string(p.unsafeGetTensorImpl()));
      const auto* state =
          found == state_.end()
              ? nullptr
              : static_cast<const torch::optim::AdamParamState*>(found->second.get());
      if (!Fusable(p) || !Fusable(p.grad()) ||
          (state != nullptr && (!Fusable(state->exp_avg()) || !Fusable(state->exp_avg_sq()))))
        return torch::optim::Adam::step(std::move(closure));
    }
  }
  torch::NoGradGuard no_grad;
  torch::Tensor loss;
  if (closure != nullptr) {
    at::AutoGradMode enable_grad(true);
    loss = closure();
  }
  std::vector<Update> updates;
  std::vector<int64_t> start{0};  // element offsets of the updates in one index space
  for (auto& group : param_groups_) {
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    for (torch::Tensor& p : group.params()) {
      if (!p.grad().defined()) continue;
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());  // Adam's own keys
      auto found = state_.find(key);
      if (found == state_.end()) {
        auto fresh = std::make_unique<torch::optim::AdamParamState>();
        fresh->step(0);
        fresh->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        fresh->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        found = state_.emplace(key, std::move(fresh)).first;
      }
      auto& state = static_cast<torch::optim::AdamParamState&>(*found->second);
      state.step(state.step() + 1);
      const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
      const double correction1 = 1 - std::pow(beta1, static_cast<double>(state.step()));
      const double correction2 = 1 - std::pow(beta2, static_cast<double>(state.step()));
      updates.push_back({p.data_ptr<float>(),
                         p.grad().data_ptr<float>(),
                         state.exp_avg().data_ptr<float>(),
                         state.exp_avg_sq().data_ptr<float>(),
                         p.numel(),
                         static_cast<float>(beta1),
                         static_cast<float>(1 - beta1),
                         static_cast<float>(beta2),
                         static_cast<float>(1 - beta2),
                         static_cast<float>(std::sqrt(correction2)),
                         static_cast<float>(o.eps()),
                         static_cast<float>(-(o.lr() / correction1))});
      start.push_back(start.back() + p.numel());
    }
  }
  ParallelBlocks(start.back(), WorkerCount(0), 16384, [&](int, int64_t begin, int64_t end) {
    // The updates this block of the index space covers, each over its overlap with the block.
    auto u = std::upper_bound(start.begin(), start.end(), begin) - start.begin() - 1;
    for (; u < static_cast<int64_t>(updates.size()) && start[u] < end; ++u) {
      const int64_t from = std::max(begin, start[u]) - start[u],
                    to = std::min(end, start[u + 1]) - start[u];
      Apply(updates[static_cast<std::size_t>(u)], from, to);
    }
  });
  return loss;
}

}  // namespace teflow
