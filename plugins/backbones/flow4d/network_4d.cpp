#include "network_4d.hpp"

#include <torch/torch.h>

#include <string>

namespace teflow::plugins::flow4d {

using sparse::Kernel;
using sparse::SparseTensor;

ConvNormActImpl::ConvNormActImpl(int64_t in, int64_t out, Kernel kernel) {
  conv_ = register_module("conv", sparse::SubMConv(in, out, std::move(kernel)));
  bn_ = register_module("bn", sparse::SparseBatchNorm(out));
}

SparseTensor ConvNormActImpl::forward(const SparseTensor& x) {
  const SparseTensor y = conv_->forward(x);
  return y.Replace(torch::leaky_relu(bn_->forward(y.features), 0.01));
}

StdbImpl::StdbImpl(int64_t in, int64_t mid, int64_t out, Kernel pool)
    : pool_kernel_(std::move(pool)) {
  const Kernel spatial{3, 3, 3, 1}, temporal{1, 1, 1, 3}, point{1, 1, 1, 1};
  s1_ = register_module("s1", ConvNormAct(in, mid, spatial));
  t1_ = register_module("t1", ConvNormAct(in, mid, temporal));
  f1_ = register_module("f1", ConvNormAct(2 * mid + in, mid, point));
  s2_ = register_module("s2", ConvNormAct(mid, mid, spatial));
  t2_ = register_module("t2", ConvNormAct(mid, mid, temporal));
  f2_ = register_module("f2", ConvNormAct(3 * mid, out, point));
  if (!pool_kernel_.empty())
    pool_ = register_module("pool", sparse::SparseDownConv(out, out, pool_kernel_));
}

SparseTensor StdbImpl::forward(const SparseTensor& x) {
  const SparseTensor f1 = f1_->forward(
      x.Replace(torch::cat({s1_->forward(x).features, t1_->forward(x).features, x.features}, 1)));
  return f2_->forward(f1.Replace(
      torch::cat({s2_->forward(f1).features, t2_->forward(f1).features, f1.features}, 1)));
}

SparseTensor StdbImpl::Pool(const SparseTensor& f2) { return pool_->forward(f2); }

Network4DImpl::Network4DImpl(int64_t m) {
  const Kernel xyz{2, 2, 2, 1}, xy{2, 2, 1, 1};
  const int64_t in[4] = {m, 2 * m, 4 * m, 4 * m}, out[4] = {2 * m, 4 * m, 4 * m, 4 * m};
  for (int i = 0; i < 4; ++i) {
    const std::string n = std::to_string(i + 1);
    encoder_plain_.push_back(register_module("enc" + n + "_a", Stdb(in[i], in[i], in[i])));
    encoder_pool_.push_back(
        register_module("enc" + n + "_b", Stdb(in[i], in[i], out[i], i == 3 ? xy : xyz)));
  }
  for (int i = 0; i < 2; ++i)
    bottleneck_.push_back(
        register_module("bottleneck" + std::to_string(i + 1), Stdb(4 * m, 4 * m, 4 * m)));
  // Decoder level i undoes encoder level 4 − i.
  const int64_t up_out[4] = {4 * m, 4 * m, 4 * m, 2 * m};
  const int64_t dec_in[4] = {8 * m, 8 * m, 8 * m, 4 * m}, dec_mid[4] = {8 * m, 8 * m, 4 * m, 2 * m},
                dec_out[4] = {4 * m, 4 * m, 4 * m, m};
  for (int i = 0; i < 4; ++i) {
    const std::string n = std::to_string(i + 1);
    up_.push_back(
        register_module("up" + n, sparse::SparseInverseConv(4 * m, up_out[i], i == 0 ? xy : xyz)));
    decoder_.push_back(register_module("dec" + n, Stdb(dec_in[i], dec_mid[i], dec_out[i])));
  }
}

SparseTensor Network4DImpl::forward(const SparseTensor& x) {
  std::vector<SparseTensor> skips;
  SparseTensor y = x;
  for (std::size_t i = 0; i < 4; ++i) {
    const SparseTensor f2 = encoder_pool_[i]->forward(encoder_plain_[i]->forward(y));
    skips.push_back(f2);
    y = encoder_pool_[i]->Pool(f2);
  }
  for (auto& b : bottleneck_) y = b->forward(y);
  for (std::size_t i = 0; i < 4; ++i) {
    const SparseTensor& skip = skips[3 - i];
    const SparseTensor up = up_[i]->forward(y, skip);
    y = decoder_[i]->forward(skip.Replace(torch::cat({up.features, skip.features}, 1)));
  }
  return y;
}

}  // namespace teflow::plugins::flow4d
