// Flow4D's 4-D network (reference networks-losses-training.md §2) on sparse tensors with
// coordinates (b, x, y, z, τ) and shape [X, Y, Z, T]. Every convolution is submanifold without
// bias, followed by BN and LeakyReLU(0.01), except the pooling and the inverse convolutions.
//
// STDB(cin, mid, cout), the spatio-temporal decomposition block:
//   S1 = act(BN(SubM (3,3,3,1) cin→mid)(x)),  T1 = act(BN(SubM (1,1,1,3) cin→mid)(x))
//   F1 = act(BN(SubM 1 [S1; T1; x] → mid)),   S2, T2 = the same two on F1 (mid→mid)
//   F2 = act(BN(SubM 1 [S2; T2; F1] → cout));  optional pool = strided (2,2,2,1) or (2,2,1,1).
// Network (m = model_size): four encoder levels of two STDBs, the second pooling (the fourth
// level keeps z), two bottleneck STDBs, and four decoder levels: inverse conv of the paired pool,
// concat [up; skip], one STDB. Channels: m, 2m, 4m, 4m down; 4m, 4m, 4m, m up. Time is never
// pooled.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/sparse_conv.hpp"

namespace teflow::plugins::flow4d {

/// SubM convolution + BN + LeakyReLU(0.01).
class ConvNormActImpl : public torch::nn::Module {
 public:
  ConvNormActImpl(int64_t in, int64_t out, sparse::Kernel kernel);
  sparse::SparseTensor forward(const sparse::SparseTensor& x);

 private:
  sparse::SubMConv conv_{nullptr};
  sparse::SparseBatchNorm bn_{nullptr};
};
TORCH_MODULE(ConvNormAct);

class StdbImpl : public torch::nn::Module {
 public:
  /// pool: {} for none, else the pooling kernel (= stride), e.g. {2, 2, 2, 1}.
  StdbImpl(int64_t in, int64_t mid, int64_t out, sparse::Kernel pool = {});
  /// F2 on x's sites.
  sparse::SparseTensor forward(const sparse::SparseTensor& x);
  /// The pooled F2 (only for a block built with a pool kernel).
  sparse::SparseTensor Pool(const sparse::SparseTensor& f2);
  const sparse::Kernel& pool_kernel() const { return pool_kernel_; }

 private:
  ConvNormAct s1_{nullptr}, t1_{nullptr}, f1_{nullptr}, s2_{nullptr}, t2_{nullptr}, f2_{nullptr};
  sparse::SparseDownConv pool_{nullptr};
  sparse::Kernel pool_kernel_;
};
TORCH_MODULE(Stdb);

class Network4DImpl : public torch::nn::Module {
 public:
  explicit Network4DImpl(int64_t m);
  /// [N, m] on (b, x, y, z, τ) sites → [N, m] on the same sites.
  sparse::SparseTensor forward(const sparse::SparseTensor& x);

 private:
  std::vector<Stdb> encoder_plain_, encoder_pool_, decoder_;
  std::vector<Stdb> bottleneck_;
  std::vector<sparse::SparseInverseConv> up_;
};
TORCH_MODULE(Network4D);

}  // namespace teflow::plugins::flow4d
