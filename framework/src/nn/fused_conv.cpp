// The fused CPU sparse convolution (fused_conv.hpp): the output-row-block plans of a rulebook, the
// autograd function, and the threading around the kernels of kernels/fused_conv_kernels.hpp.
//
// Plans. A plan groups a direction's pairs by blocks of kBlockRows output rows: per offset the
// pairs must be in ascending output row, so a block's pairs of offset r are one range, found by a
// scan (bounds [K, nb + 1]). Submanifold pairs and the inverse convolution's pairs are already in
// that order and the plan is only the bounds; others (a strided convolution's, sorted by input
// row) are copied in output order first. Plans are built on first use and kept with the rulebook,
// which every layer of a level shares, so they cost once per level and network input.
//
// Backward: dX = Σ over the transposed pairs of dY[out] · W_rᵀ — the same kernel over the plan of
// the pairs with input and output swapped; for a submanifold rulebook those are its own pairs with
// the offsets mirrored (offset K−1−r, weights W_(K−1−r)ᵀ), so no second plan is built. dW_r =
// Σ_p x[in_p]ᵀ · dY[out_p] over the offset-major pairs of the rulebook in chunks, each thread
// into its own [K, C_in, C_out] accumulator, summed at the end.
#include "fused_conv.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <vector>

#include "conv_profile_internal.hpp"
#include "kernels/fused_conv_kernels.hpp"

namespace teflow::sparse {

namespace {

constexpr int64_t kBlockRows = 128;         // output rows a thread accumulates at a time
constexpr int64_t kWeightGradChunk = 2048;  // pairs per unit of the weight-gradient loop

// The pairs of one direction grouped by output-row blocks (tensors so autograd can keep them).
struct OutputPlan {
  torch::Tensor in, out;  // [P] int64: the rulebook's own, or copies in output order
  torch::Tensor bounds;   // [K, nb + 1] int64
  int64_t num_out = 0;

  int64_t blocks() const { return bounds.size(1) - 1; }
  kernels::RowBlocks View() const {
    kernels::RowBlocks v;
    v.in = in.data_ptr<int64_t>();
    v.out = out.data_ptr<int64_t>();
    v.bounds = bounds.data_ptr<int64_t>();
    v.offsets = bounds.size(0);
    v.blocks = blocks();
    v.block_rows = kBlockRows;
    v.num_out = num_out;
    return v;
  }
};

bool AscendingPerOffset(const int64_t* out, const std::vector<int64_t>& start) {
  for (std::size_t r = 0; r + 1 < start.size(); ++r)
    for (int64_t p = start[r] + 1; p < start[r + 1]; ++p)
      if (out[p] <= out[p - 1]) return false;
  return true;
}

// A plan of the pairs (in[p] → out[p]) grouped per offset by `start`, outputs in [0, num_out).
OutputPlan BuildPlan(const torch::Tensor& in_index,
                     const torch::Tensor& out_index,
                     const std::vector<int64_t>& start,
                     int64_t num_out) {
  detail::ProfileScope scope(detail::ProfilePart::kRulebook);
  const int64_t k = static_cast<int64_t>(start.size()) - 1;
  OutputPlan plan;
  plan.num_out = num_out;
  plan.in = in_index;
  plan.out = out_index;
  if (!AscendingPerOffset(out_index.data_ptr<int64_t>(), start)) {
    // Every output row appears at most once per offset: place each pair at its output row, then
    // read the rows in order.
    plan.in = torch::empty_like(in_index);
    plan.out = torch::empty_like(out_index);
    const int64_t* src_in = in_index.data_ptr<int64_t>();
    const int64_t* src_out = out_index.data_ptr<int64_t>();
    int64_t* dst_in = plan.in.data_ptr<int64_t>();
    int64_t* dst_out = plan.out.data_ptr<int64_t>();
    std::vector<int64_t> partner(static_cast<std::size_t>(num_out), -1);
    for (int64_t r = 0; r < k; ++r) {
      for (int64_t p = start[r]; p < start[r + 1]; ++p) partner[src_out[p]] = src_in[p];
      int64_t q = start[r];
      for (int64_t o = 0; o < num_out; ++o) {
        if (partner[o] < 0) continue;
        dst_in[q] = partner[o];
        dst_out[q] = o;
        ++q;
        partner[o] = -1;
      }
      TORCH_CHECK(
          q == start[r + 1], "sparse convolution: offset ", r, " pairs an output row twice");
    }
  }
  const int64_t blocks = (num_out + kBlockRows - 1) / kBlockRows;
  plan.bounds = torch::empty({k, blocks + 1}, torch::kInt64);
  int64_t* bounds = plan.bounds.data_ptr<int64_t>();
  const int64_t* out = plan.out.data_ptr<int64_t>();
  for (int64_t r = 0; r < k; ++r) {
    int64_t p = start[r];
    for (int64_t b = 0; b < blocks; ++b) {
      while (p < start[r + 1] && out[p] < b * kBlockRows) ++p;
      bounds[r * (blocks + 1) + b] = p;
    }
    bounds[r * (blocks + 1) + blocks] = start[r + 1];
  }
  return plan;
}

}  // namespace

// Kept with the rulebook (teflow/nn/rulebook.hpp declares it).
struct FusedPlans {
  std::shared_ptr<const OutputPlan> forward;     // the rulebook's pairs
  std::shared_ptr<const OutputPlan> transposed;  // in and out swapped (not for mirror-symmetric)
};

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

std::mutex g_plan_mutex;  // plans are built once; uncontended after that

// The rulebook's plans, built on first use; `transposed` is the forward plan for a
// mirror-symmetric rulebook (its dX runs on its own pairs).
FusedPlans Plans(const Rulebook& rb, bool need_transposed) {
  std::lock_guard<std::mutex> lock(g_plan_mutex);
  if (!rb.fused) rb.fused = std::make_shared<FusedPlans>();
  FusedPlans& f = *rb.fused;
  if (!f.forward)
    f.forward = std::make_shared<OutputPlan>(
        BuildPlan(rb.in_index, rb.out_index, rb.offset_start, rb.num_out));
  if (need_transposed && !rb.mirror_symmetric && !f.transposed)
    f.transposed = std::make_shared<OutputPlan>(
        BuildPlan(rb.out_index, rb.in_index, rb.offset_start, rb.num_in));
  return {f.forward, rb.mirror_symmetric ? f.forward : f.transposed};
}

kernels::KernelSet KernelsFor(const torch::Tensor& x, int64_t cout) {
  if (x.scalar_type() == torch::kDouble) return kernels::GenericKernelsDouble();
  const kernels::KernelSet active = kernels::ActiveFloatKernels();
  return active.supports(cout) ? active : kernels::GenericKernelsFloat();
}

// y [plan.num_out, C_out] = Σ over the plan's pairs of x[in] · w[r]; x [*, C_in], w [K, C_in,
// C_out] contiguous, same dtype.
torch::Tensor ForwardProduct(const torch::Tensor& x,
                             const torch::Tensor& w,
                             const OutputPlan& plan) {
  const int64_t cin = w.size(1), cout = w.size(2);
  torch::Tensor y = torch::empty({plan.num_out, cout}, x.options());
  const kernels::RowBlocks view = plan.View();
  kernels::ForwardArgs args;
  args.plan = &view;
  args.x = x.data_ptr();
  args.w = w.data_ptr();
  args.y = y.data_ptr();
  args.cin = cin;
  args.cout = cout;
  const kernels::KernelSet ks = KernelsFor(x, cout);
  const int64_t blocks = view.blocks;
  const int64_t macs = plan.in.numel() * cin * cout;
  detail::AddMacs(macs);
  // Wake the other threads only for at least ~64k multiply–adds each.
  const int64_t grain = std::max<int64_t>(1, blocks * 65536 / std::max<int64_t>(1, macs));
  detail::ProfileScope scope(detail::ProfilePart::kFused);
  at::parallel_for(0, blocks, grain, [&](int64_t b0, int64_t b1) { ks.forward(args, b0, b1); });
  return y;
}

// grad_w [K, C_in, C_out] = Σ_r Σ_p x[in_p]ᵀ · dy[out_p] over the rulebook's pairs.
torch::Tensor WeightGradient(const torch::Tensor& x,
                             const torch::Tensor& dy,
                             const torch::Tensor& in_index,
                             const torch::Tensor& out_index,
                             const std::vector<int64_t>& start) {
  const int64_t k = static_cast<int64_t>(start.size()) - 1, cin = x.size(1), cout = dy.size(1);
  struct Chunk {
    int64_t r, p0, p1;
  };
  std::vector<Chunk> chunks;
  for (int64_t r = 0; r < k; ++r)
    for (int64_t p = start[r]; p < start[r + 1]; p += kWeightGradChunk)
      chunks.push_back({r, p, std::min(p + kWeightGradChunk, start[r + 1])});
  const int64_t macs = (start.empty() ? 0 : start.back()) * cin * cout;
  detail::AddMacs(macs);
  // One accumulator per group of chunks, the groups as many as the threads that pay off.
  const int64_t n = static_cast<int64_t>(chunks.size());
  const int64_t groups = std::max<int64_t>(
      1, std::min({static_cast<int64_t>(at::get_num_threads()), n, macs / 65536}));
  std::vector<torch::Tensor> partial(static_cast<std::size_t>(groups));
  for (auto& t : partial) t = torch::zeros({k, cin, cout}, x.options());
  const kernels::KernelSet ks = KernelsFor(x, cout);
  const std::size_t elem = x.element_size();
  detail::ProfileScope scope(detail::ProfilePart::kFused);
  at::parallel_for(0, groups, 1, [&](int64_t g0, int64_t g1) {
    for (int64_t g = g0; g < g1; ++g) {
      char* acc = static_cast<char*>(partial[static_cast<std::size_t>(g)].data_ptr());
      for (int64_t c = g * n / groups; c < (g + 1) * n / groups; ++c) {
        kernels::WeightGradArgs args;
        args.in = in_index.data_ptr<int64_t>();
        args.out = out_index.data_ptr<int64_t>();
        args.p0 = chunks[c].p0;
        args.p1 = chunks[c].p1;
        args.x = x.data_ptr();
        args.dy = dy.data_ptr();
        args.dw = acc + static_cast<std::size_t>(chunks[c].r * cin * cout) * elem;
        args.cin = cin;
        args.cout = cout;
        ks.weight_grad(args);
      }
    }
  });
  for (std::size_t t = 1; t < partial.size(); ++t) partial[0].add_(partial[t]);
  return partial[0];
}

torch::Tensor PlanTensor(const std::vector<int64_t>& v) { return torch::tensor(v, torch::kInt64); }

std::vector<int64_t> FromPlanTensor(const torch::Tensor& t) {
  return std::vector<int64_t>(t.data_ptr<int64_t>(), t.data_ptr<int64_t>() + t.numel());
}

class FusedFunction : public torch::autograd::Function<FusedFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               const torch::Tensor& x,
                               const torch::Tensor& weight,
                               const Rulebook* rb,
                               bool grad,
                               bool grad_x) {
    // (Autograd runs this with gradients off: whether they are wanted is decided by the caller.)
    const FusedPlans plans = Plans(*rb, grad_x);
    const torch::Tensor xc = x.contiguous(), wc = weight.contiguous();
    if (grad) {
      ctx->save_for_backward({xc, wc});
      ctx->saved_data["in"] = rb->in_index;
      ctx->saved_data["out"] = rb->out_index;
      ctx->saved_data["start"] = PlanTensor(rb->offset_start);
      ctx->saved_data["mirror"] = rb->mirror_symmetric;
      if (plans.transposed) {
        ctx->saved_data["t_in"] = plans.transposed->in;
        ctx->saved_data["t_out"] = plans.transposed->out;
        ctx->saved_data["t_bounds"] = plans.transposed->bounds;
        ctx->saved_data["t_rows"] = plans.transposed->num_out;
      }
    }
    return ForwardProduct(xc, wc, *plans.forward);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& weight = saved[1];
    const torch::Tensor dy = grad_outputs[0].contiguous();
    torch::Tensor grad_x, grad_w;
    if (ctx->needs_input_grad(0)) {
      OutputPlan plan;
      plan.in = ctx->saved_data["t_in"].toTensor();
      plan.out = ctx->saved_data["t_out"].toTensor();
      plan.bounds = ctx->saved_data["t_bounds"].toTensor();
      plan.num_out = ctx->saved_data["t_rows"].toInt();
      // The transposed product's weights: W_rᵀ, or W_(K−1−r)ᵀ over a mirror-symmetric plan.
      torch::Tensor wt = ctx->saved_data["mirror"].toBool() ? weight.flip(0) : weight;
      wt = wt.transpose(1, 2).contiguous();
      grad_x = ForwardProduct(dy, wt, plan);
    }
    if (ctx->needs_input_grad(1)) {
      grad_w = WeightGradient(x,
                              dy,
                              ctx->saved_data["in"].toTensor(),
                              ctx->saved_data["out"].toTensor(),
                              FromPlanTensor(ctx->saved_data["start"].toTensor()));
    }
    return {grad_x, grad_w, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor ApplyFused(const torch::Tensor& x, const torch::Tensor& weight, const Rulebook& rb) {
  TORCH_CHECK(x.device().is_cpu() && weight.device().is_cpu(),
              "sparse convolution: the fused kernel needs CPU tensors");
  TORCH_CHECK(x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kDouble,
              "sparse convolution: the fused kernel takes float32 or float64 features, not ",
              x.scalar_type());
  const torch::Tensor w = weight.to(x.scalar_type());
  const bool grad = torch::GradMode::is_enabled() && (x.requires_grad() || w.requires_grad());
  return FusedFunction::apply(x, w, &rb, grad, grad && x.requires_grad());
}

}  // namespace teflow::sparse
