#include "teflow/dist/gradient_averager.hpp"

#include <torch/torch.h>

#include <exception>
#include <map>
#include <mutex>
#include <string>

namespace teflow {

struct GradientAverager::State {
  struct Bucket {
    std::vector<int64_t> params;  // indices into `parameters`
    std::vector<int64_t> offset;  // element offset of each in `flat`
    torch::Tensor flat;           // [numel] float32
    int64_t ready = 0;            // gradients copied in this step
    std::unique_ptr<ProcessGroup::Pending> pending;
  };
  std::vector<torch::Tensor> parameters;
  ProcessGroup* group = nullptr;
  bool overlap = true;
  std::vector<Bucket> buckets;
  std::vector<int64_t> bucket_of, slot_of;          // per parameter
  std::vector<char> have;                           // per parameter: gradient copied this step
  std::vector<std::pair<int64_t, unsigned>> hooks;  // (parameter, hook handle), removed at the end
  int64_t next_to_start = 0;
  bool armed = false;
  std::exception_ptr failure;  // a collective that failed inside a hook, rethrown by FinishStep
  std::mutex mutex;

  // Starts every bucket from next_to_start on that is complete (or, at the end, all of them).
  void StartReady(bool all) {
    while (next_to_start < static_cast<int64_t>(buckets.size())) {
      Bucket& b = buckets[static_cast<std::size_t>(next_to_start)];
      if (!all && b.ready < static_cast<int64_t>(b.params.size())) return;
      b.pending = group->AllReduceSumAsync(b.flat);
      ++next_to_start;
    }
  }

  void Copy(int64_t p, const torch::Tensor& grad) {
    Bucket& b = buckets[static_cast<std::size_t>(bucket_of[static_cast<std::size_t>(p)])];
    const int64_t slot = slot_of[static_cast<std::size_t>(p)];
    const int64_t n = parameters[static_cast<std::size_t>(p)].numel();
    b.flat.narrow(0, b.offset[static_cast<std::size_t>(slot)], n).copy_(grad.reshape({-1}));
    if (!have[static_cast<std::size_t>(p)]) {
      have[static_cast<std::size_t>(p)] = 1;
      ++b.ready;
    }
  }
};

GradientAverager::GradientAverager(std::vector<torch::Tensor> parameters,
                                   ProcessGroup& group,
                                   int64_t bucket_bytes,
                                   bool overlap)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.parameters = std::move(parameters);
  s.group = &group;
  s.overlap = overlap;
  const int64_t n = static_cast<int64_t>(s.parameters.size());
  s.bucket_of.assign(static_cast<std::size_t>(n), -1);
  s.slot_of.assign(static_cast<std::size_t>(n), -1);
  s.have.assign(static_cast<std::size_t>(n), 0);
  int64_t bytes = 0;
  for (int64_t p = n - 1; p >= 0; --p) {  // reverse registration order
    const torch::Tensor& t = s.parameters[static_cast<std::size_t>(p)];
    if (!t.requires_grad()) continue;
    if (t.scalar_type() != torch::kFloat32 || !t.device().is_cpu()) {
      throw DistributedError(
          "GradientAverager: parameter " + std::to_string(p) + " is " +
          std::string(c10::toString(t.scalar_type())) + " on " + t.device().str() +
          "; data-parallel training over Gloo needs float32 parameters on the CPU");
    }
    const int64_t size = t.numel() * 4;
    if (s.buckets.empty() || bucket_bytes <= 0 || (bytes + size > bucket_bytes && bytes > 0)) {
      s.buckets.emplace_back();
      bytes = 0;
    }
    State::Bucket& b = s.buckets.back();
    s.bucket_of[static_cast<std::size_t>(p)] = static_cast<int64_t>(s.buckets.size()) - 1;
    s.slot_of[static_cast<std::size_t>(p)] = static_cast<int64_t>(b.params.size());
    b.offset.push_back(b.params.empty()
                           ? 0
                           : b.offset.back() +
                                 s.parameters[static_cast<std::size_t>(b.params.back())].numel());
    b.params.push_back(p);
    bytes += size;
  }
  for (State::Bucket& b : s.buckets) {
    const int64_t total =
        b.offset.back() + s.parameters[static_cast<std::size_t>(b.params.back())].numel();
    b.flat = torch::zeros({total}, torch::kFloat32);
  }
  if (overlap) {
    State* raw = state_.get();
    for (int64_t p = 0; p < n; ++p) {
      torch::Tensor& t = s.parameters[static_cast<std::size_t>(p)];
      if (!t.requires_grad()) continue;
      const unsigned handle = t.register_hook([raw, p](const torch::Tensor& grad) {
        std::lock_guard<std::mutex> lock(raw->mutex);
        if (!raw->armed || raw->failure) return;
        try {  // never throw through the autograd engine: FinishStep reports it
          raw->Copy(p, grad);
          raw->StartReady(/*all=*/false);
        } catch (...) {
          raw->failure = std::current_exception();
        }
      });
      s.hooks.emplace_back(p, handle);
    }
  }
}

GradientAverager::~GradientAverager() {
  // A collective still in flight (an exception between BeginStep and FinishStep) must finish
  // before its buffer goes away; its own failure is already being reported.
  if (!state_) return;
  for (const auto& [p, handle] : state_->hooks)
    state_->parameters[static_cast<std::size_t>(p)].remove_hook(handle);
  for (State::Bucket& b : state_->buckets) {
    if (!b.pending) continue;
    try {
      b.pending->Wait();
    } catch (const std::exception&) {
    }
  }
}

void GradientAverager::BeginStep() {
  State& s = *state_;
  std::lock_guard<std::mutex> lock(s.mutex);
  for (State::Bucket& b : s.buckets) {
    b.flat.zero_();
    b.ready = 0;
    b.pending.reset();
  }
  std::fill(s.have.begin(), s.have.end(), 0);
  s.next_to_start = 0;
  s.failure = nullptr;
  s.armed = true;
}

void GradientAverager::FinishStep() {
  State& s = *state_;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.armed = false;
    if (s.failure) std::rethrow_exception(s.failure);
    if (!s.overlap) {  // copy every gradient now
      for (int64_t p = 0; p < static_cast<int64_t>(s.parameters.size()); ++p) {
        const torch::Tensor& g = s.parameters[static_cast<std::size_t>(p)].grad();
        if (s.bucket_of[static_cast<std::size_t>(p)] >= 0 && g.defined()) s.Copy(p, g);
      }
    }
    s.StartReady(/*all=*/true);
  }
  const double inverse = 1.0 / static_cast<double>(s.group->world_size());
  for (State::Bucket& b : s.buckets) {
    b.pending->Wait();
    b.pending.reset();
    b.flat.mul_(inverse);
    for (std::size_t k = 0; k < b.params.size(); ++k) {
      torch::Tensor& t = s.parameters[static_cast<std::size_t>(b.params[k])];
      const torch::Tensor mean = b.flat.narrow(0, b.offset[k], t.numel()).view(t.sizes());
      torch::NoGradGuard no_grad;
      if (t.grad().defined()) {
        t.mutable_grad().copy_(mean);
      } else {
        t.mutable_grad() = mean.clone();
      }
    }
  }
}

int64_t GradientAverager::buckets() const { return static_cast<int64_t>(state_->buckets.size()); }

const std::vector<int64_t>& GradientAverager::BucketParameters(int64_t b) const {
  return state_->buckets.at(static_cast<std::size_t>(b)).params;
}

void BroadcastFromRankZero(const torch::nn::Module& module, ProcessGroup& group) {
  std::vector<torch::Tensor> state = module.parameters();
  for (const torch::Tensor& b : module.buffers()) state.push_back(b);
  BroadcastFromRankZero(state, group);
}

void BroadcastFromRankZero(const std::vector<torch::Tensor>& tensors, ProcessGroup& group) {
  if (group.world_size() == 1) return;
  std::map<c10::ScalarType, std::vector<torch::Tensor>> by_type;
  for (const torch::Tensor& t : tensors)
    if (t.defined() && t.numel() > 0) by_type[t.scalar_type()].push_back(t);
  torch::NoGradGuard no_grad;
  for (auto& [type, list] : by_type) {
    std::vector<torch::Tensor> flat{torch::cat([&] {
      std::vector<torch::Tensor> views;
      for (const torch::Tensor& t : list) views.push_back(t.detach().reshape({-1}));
      return views;
    }())};
    group.Broadcast(flat, 0);
    int64_t at = 0;
    for (const torch::Tensor& t : list) {
      t.detach().copy_(flat[0].narrow(0, at, t.numel()).view(t.sizes()));
      at += t.numel();
    }
  }
}

}  // namespace teflow
