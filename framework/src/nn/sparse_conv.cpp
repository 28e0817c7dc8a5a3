// Sparse convolution (teflow/nn/sparse_conv.hpp): the fused CPU product (its kernels in
// kernels/), the per-offset gather–GEMM–scatter product, and the LibTorch-ops product.
#include "teflow/nn/sparse_conv.hpp"

#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/torch.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "conv_profile_internal.hpp"
#include "fused_conv.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"

namespace teflow::sparse {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Rows per parallel chunk: at least 64k values, so waking the (sleeping) workers pays off;
// smaller copies run on the calling thread.
int64_t RowGrain(int64_t channels) {
  return std::max<int64_t>(1, 65536 / std::max<int64_t>(1, channels));
}

// dst[p, :] = src[index[p], :] for p in [0, P).
template <class T>
void GatherRows(const torch::Tensor& src, const int64_t* index, int64_t pairs, torch::Tensor& dst) {
  const int64_t c = src.size(1);
  const T* s = src.data_ptr<T>();
  T* d = dst.data_ptr<T>();
  at::parallel_for(0, pairs, RowGrain(c), [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p)
      std::memcpy(d + p * c, s + index[p] * c, sizeof(T) * static_cast<std::size_t>(c));
  });
}

// dst[index[p], :] += src[p, :]; the rows of `index` are distinct, so blocks never collide.
template <class T>
void ScatterAddRows(const torch::Tensor& src,
                    const int64_t* index,
                    int64_t pairs,
                    torch::Tensor& dst) {
  const int64_t c = src.size(1);
  const T* s = src.data_ptr<T>();
  T* d = dst.data_ptr<T>();
  at::parallel_for(0, pairs, RowGrain(c), [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      T* out = d + index[p] * c;
      const T* in = s + p * c;
      for (int64_t j = 0; j < c; ++j) out[j] += in[j];
    }
  });
}

// The most pairs of one offset other than the identity (the size of the reused buffers).
int64_t MaxPairs(const std::vector<int64_t>& start, int64_t identity) {
  int64_t most = 0;
  for (int64_t r = 0; r + 1 < static_cast<int64_t>(start.size()); ++r)
    if (r != identity) most = std::max(most, start[r + 1] - start[r]);
  return most;
}

// out[out_r] += x[in_r] · w[r] for every offset.
template <class T>
void Accumulate(const torch::Tensor& x,
                const torch::Tensor& w,
                const int64_t* in,
                const int64_t* out,
                const std::vector<int64_t>& start,
                int64_t identity,
                torch::Tensor& result) {
  const int64_t k = static_cast<int64_t>(start.size()) - 1;
  const int64_t max_pairs = MaxPairs(start, identity);
  const int64_t cin = x.size(1), cout = result.size(1);
  torch::Tensor gathered = torch::empty({max_pairs, cin}, x.options());
  torch::Tensor product = torch::empty({max_pairs, cout}, x.options());
  for (int64_t r = 0; r < k; ++r) {
    const int64_t n = start[r + 1] - start[r];
    if (n == 0) continue;
    const torch::Tensor wr = w[r];
    detail::AddMacs(n * cin * cout);
    if (r == identity) {
      detail::ProfileScope scope(detail::ProfilePart::kGemm);
      result.addmm_(x, wr);
      continue;
    }
    torch::Tensor g = gathered.narrow(0, 0, n), h = product.narrow(0, 0, n);
    {
      detail::ProfileScope scope(detail::ProfilePart::kGather);
      GatherRows<T>(x, in + start[r], n, g);
    }
    {
      detail::ProfileScope scope(detail::ProfilePart::kGemm);
      torch::mm_out(h, g, wr);
    }
    detail::ProfileScope scope(detail::ProfilePart::kScatter);
    ScatterAddRows<T>(h, out + start[r], n, result);
  }
}

// The backward pass, one offset at a time, gathering dout[out_r] once for both products:
//   grad_w[r] = x[in_r]ᵀ · dout[out_r]        (when grad_w is defined)
//   grad_x[in_r] += dout[out_r] · W_rᵀ        (when grad_x is defined)
template <class T>
void Backward(const torch::Tensor& x,
              const torch::Tensor& w,
              const torch::Tensor& grad_out,
              const int64_t* in,
              const int64_t* out,
              const std::vector<int64_t>& start,
              int64_t identity,
              torch::Tensor& grad_x,
              torch::Tensor& grad_w) {
  const int64_t k = static_cast<int64_t>(start.size()) - 1;
  const int64_t cin = x.size(1), cout = grad_out.size(1);
  const int64_t max_pairs = MaxPairs(start, identity);
  torch::Tensor gx = torch::empty({max_pairs, cin}, x.options());   // x[in_r], then dx rows
  torch::Tensor go = torch::empty({max_pairs, cout}, x.options());  // dout[out_r]
  for (int64_t r = 0; r < k; ++r) {
    const int64_t n = start[r + 1] - start[r];
    if (n == 0) {
      if (grad_w.defined()) grad_w[r].zero_();
      continue;
    }
    detail::AddMacs(n * cin * cout * ((grad_w.defined() ? 1 : 0) + (grad_x.defined() ? 1 : 0)));
    if (r == identity) {
      detail::ProfileScope scope(detail::ProfilePart::kGemm);
      if (grad_w.defined()) {
        torch::Tensor slot = grad_w[r];
        torch::mm_out(slot, x.t(), grad_out);
      }
      if (grad_x.defined()) grad_x.addmm_(grad_out, w[r].t());
      continue;
    }
    torch::Tensor a = gx.narrow(0, 0, n), b = go.narrow(0, 0, n);
    {
      detail::ProfileScope scope(detail::ProfilePart::kGather);
      GatherRows<T>(grad_out, out + start[r], n, b);
      if (grad_w.defined()) GatherRows<T>(x, in + start[r], n, a);
    }
    {
      detail::ProfileScope scope(detail::ProfilePart::kGemm);
      if (grad_w.defined()) {
        torch::Tensor slot = grad_w[r];
        torch::mm_out(slot, a.t(), b);
      }
      if (grad_x.defined()) torch::mm_out(a, b, w[r].t());
    }
    if (grad_x.defined()) {
      detail::ProfileScope scope(detail::ProfilePart::kScatter);
      ScatterAddRows<T>(a, in + start[r], n, grad_x);
    }
  }
}

class GemmFunction : public torch::autograd::Function<GemmFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               const torch::Tensor& x,
                               const torch::Tensor& weight,
                               const Rulebook* rb) {
    ctx->saved_data["in"] = rb->in_index;
    ctx->saved_data["out"] = rb->out_index;
    ctx->saved_data["start"] = torch::tensor(rb->offset_start, torch::kInt64);
    ctx->saved_data["identity"] = rb->identity_offset;
    ctx->save_for_backward({x, weight});
    const torch::Tensor xc = x.contiguous(), wc = weight.contiguous();
    torch::Tensor result = torch::zeros({rb->num_out, weight.size(2)}, x.options());
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "sparse_conv_forward", [&] {
      Accumulate<scalar_t>(xc,
                           wc,
                           rb->in_index.data_ptr<int64_t>(),
                           rb->out_index.data_ptr<int64_t>(),
                           rb->offset_start,
                           rb->identity_offset,
                           result);
    });
    return result;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor x = saved[0].contiguous(), weight = saved[1].contiguous();
    const torch::Tensor grad_out = grad_outputs[0].contiguous();
    const torch::Tensor in = ctx->saved_data["in"].toTensor(),
                        out = ctx->saved_data["out"].toTensor();
    const torch::Tensor start_t = ctx->saved_data["start"].toTensor();
    const std::vector<int64_t> start(start_t.data_ptr<int64_t>(),
                                     start_t.data_ptr<int64_t>() + start_t.numel());
    const int64_t identity = ctx->saved_data["identity"].toInt();
    torch::Tensor grad_x, grad_w;
    if (ctx->needs_input_grad(0)) grad_x = torch::zeros_like(x);
    if (ctx->needs_input_grad(1)) grad_w = torch::empty_like(weight);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "sparse_conv_backward", [&] {
      Backward<scalar_t>(x,
                         weight,
                         grad_out,
                         in.data_ptr<int64_t>(),
                         out.data_ptr<int64_t>(),
                         start,
                         identity,
                         grad_x,
                         grad_w);
    });
    return {grad_x, grad_w, torch::Tensor()};
  }
};

torch::Tensor ApplyWithTorchOps(const torch::Tensor& x,
                                const torch::Tensor& weight,
                                const Rulebook& rb) {
  torch::Tensor result = torch::zeros({rb.num_out, weight.size(2)}, x.options());
  const torch::Tensor in = rb.in_index.to(x.device()), out = rb.out_index.to(x.device());
  for (int64_t r = 0; r < rb.offsets(); ++r) {
    const int64_t begin = rb.offset_start[r], n = rb.offset_start[r + 1] - begin;
    if (n == 0) continue;
    if (r == rb.identity_offset) {
      result = result + x.mm(weight[r]);
      continue;
    }
    result = result.index_add(
        0, out.narrow(0, begin, n), x.index_select(0, in.narrow(0, begin, n)).mm(weight[r]));
  }
  return result;
}

torch::Tensor InitWeight(torch::nn::Module& m,
                         int64_t in_channels,
                         int64_t out_channels,
                         int64_t k) {
  if (in_channels < 1 || out_channels < 1) {
    throw ShapeError("sparse convolution: channels must be >= 1, got " +
                     std::to_string(in_channels) + " -> " + std::to_string(out_channels));
  }
  const double bound = 1.0 / std::sqrt(static_cast<double>(in_channels * k));
  return m.register_parameter("weight",
                              torch::empty({k, in_channels, out_channels}).uniform_(-bound, bound));
}

}  // namespace

TEFLOW_ENUM_NAMES(ConvBackend,
                  {ConvBackend::kAuto, "auto"},
                  {ConvBackend::kCpuFused, "cpu_fused"},
                  {ConvBackend::kCpuGemm, "cpu_gemm"},
                  {ConvBackend::kTorchOps, "torch_ops"})

namespace {

// The starting CPU back end: TEFLOW_CONV_BACKEND (cpu_fused, cpu_gemm, torch_ops) if set.
int InitialCpuBackend() {
  const char* env = std::getenv("TEFLOW_CONV_BACKEND");
  if (env == nullptr || *env == '\0') return static_cast<int>(ConvBackend::kCpuFused);
  ConvBackend backend = ConvBackend::kAuto;
  try {
    backend = ConvBackendNamed(env);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("TEFLOW_CONV_BACKEND: ") + e.what());
  }
  if (backend == ConvBackend::kAuto)
    throw ConfigError("TEFLOW_CONV_BACKEND=auto: name a back end (cpu_fused, cpu_gemm, torch_ops)");
  return static_cast<int>(backend);
}

std::atomic<int> g_cpu_backend{-1};

}  // namespace

void SetCpuConvBackend(ConvBackend backend) {
  if (backend == ConvBackend::kAuto)
    throw ConfigError(
        "SetCpuConvBackend: name a back end (cpu_fused, cpu_gemm, torch_ops), not auto");
  g_cpu_backend.store(static_cast<int>(backend));
}

ConvBackend CpuConvBackend() {
  int backend = g_cpu_backend.load(std::memory_order_relaxed);
  if (backend < 0) {
    backend = InitialCpuBackend();
    g_cpu_backend.store(backend);
  }
  return static_cast<ConvBackend>(backend);
}

const char* ConvBackendName(ConvBackend backend) { return EnumName(backend); }

ConvBackend ConvBackendNamed(const std::string& name) {
  for (const auto& [backend, text] : TeflowEnumNames(static_cast<const ConvBackend*>(nullptr)))
    if (name == text) return backend;
  throw ConfigError("'" + name +
                    "' is not a sparse-convolution back end; use cpu_fused, cpu_gemm or torch_ops");
}

int64_t KernelVolume(const std::vector<int64_t>& kernel) {
  int64_t k = 1;
  for (int64_t e : kernel) k *= e;
  return k;
}

torch::Tensor ApplyRulebook(const torch::Tensor& x,
                            const torch::Tensor& weight,
                            const Rulebook& rulebook,
                            ConvBackend backend) {
  RECORD_FUNCTION("teflow::sparse_conv", std::vector<c10::IValue>());
  TORCH_CHECK(x.dim() == 2 && x.size(0) == rulebook.num_in,
              "sparse convolution: features ",
              x.sizes(),
              " for ",
              rulebook.num_in,
              " input sites");
  TORCH_CHECK(
      weight.dim() == 3 && weight.size(0) == rulebook.offsets() && weight.size(1) == x.size(1),
      "sparse convolution: weight ",
      weight.sizes(),
      " for ",
      rulebook.offsets(),
      " offsets and ",
      x.size(1),
      " input channels");
  if (backend == ConvBackend::kAuto)
    backend = x.device().is_cpu() ? CpuConvBackend() : ConvBackend::kTorchOps;
  if (backend == ConvBackend::kCpuFused) return ApplyFused(x, weight, rulebook);
  if (backend == ConvBackend::kCpuGemm) {
    TORCH_CHECK(x.device().is_cpu(), "sparse convolution: the CPU GEMM path needs CPU tensors");
    return GemmFunction::apply(x, weight.to(x.scalar_type()), &rulebook);
  }
  return ApplyWithTorchOps(x, weight, rulebook);
}

int64_t RulebookMacs(const Rulebook& rulebook, int64_t in_channels, int64_t out_channels) {
  return rulebook.pairs() * in_channels * out_channels;
}

SubMConvImpl::SubMConvImpl(int64_t in_channels,
                           int64_t out_channels,
                           std::vector<int64_t> kernel,
                           bool with_bias)
    : kernel_(std::move(kernel)) {
  const int64_t k = KernelVolume(kernel_);
  weight = InitWeight(*this, in_channels, out_channels, k);
  if (with_bias) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(in_channels * k));
    bias = register_parameter("bias", torch::empty({out_channels}).uniform_(-bound, bound));
  }
}

SparseTensor SubMConvImpl::forward(const SparseTensor& x) {
  torch::Tensor y;
  if (KernelVolume(kernel_) == 1) {
    y = x.features.mm(weight[0]);  // 1×1: no neighbours, no rulebook
  } else {
    y = ApplyRulebook(x.features, weight, x.cache->Submanifold(x, kernel_), backend);
  }
  if (bias.defined()) y = y + bias;
  return x.Replace(y);
}

SparseDownConvImpl::SparseDownConvImpl(int64_t in_channels,
                                       int64_t out_channels,
                                       std::vector<int64_t> kernel)
    : kernel_(std::move(kernel)) {
  weight = InitWeight(*this, in_channels, out_channels, KernelVolume(kernel_));
}

SparseTensor SparseDownConvImpl::forward(const SparseTensor& x) {
  const Downsampled& down = x.cache->Strided(x, kernel_);
  SparseTensor y;
  y.features = ApplyRulebook(x.features, weight, down.rulebook, backend);
  y.coords = down.coords;
  y.spatial_shape = down.spatial_shape;
  y.batch_size = x.batch_size;
  y.cache = x.cache;
  return y;
}

SparseInverseConvImpl::SparseInverseConvImpl(int64_t in_channels,
                                             int64_t out_channels,
                                             std::vector<int64_t> kernel)
    : kernel_(std::move(kernel)) {
  weight = InitWeight(*this, in_channels, out_channels, KernelVolume(kernel_));
}

SparseTensor SparseInverseConvImpl::forward(const SparseTensor& x, const SparseTensor& fine) {
  if (x.cache != fine.cache) {
    throw ShapeError(
        "sparse inverse convolution: its input and the fine level come from different network "
        "inputs");
  }
  return fine.Replace(
      ApplyRulebook(x.features, weight, x.cache->Inverse(x, fine, kernel_), backend));
}

}  // namespace teflow::sparse
