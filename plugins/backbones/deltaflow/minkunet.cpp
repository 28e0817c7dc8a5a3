#include "minkunet.hpp"

#include <torch/torch.h>

#include <string>

namespace teflow::plugins::deltaflow {
namespace {

using sparse::Kernel;
using sparse::SparseTensor;

}  // namespace

ResBlockImpl::ResBlockImpl(int64_t in, int64_t out) {
  conv1_ = register_module("conv1", sparse::SubMConv(in, out, Kernel{3, 3, 3}));
  bn1_ = register_module("bn1", sparse::SparseBatchNorm(out));
  conv2_ = register_module("conv2", sparse::SubMConv(out, out, Kernel{3, 3, 3}));
  bn2_ = register_module("bn2", sparse::SparseBatchNorm(out));
  if (in != out) {
    shortcut_ =
        register_module("shortcut", sparse::SubMConv(in, out, Kernel{1, 1, 1}, /*bias=*/true));
    shortcut_bn_ = register_module("shortcut_bn", sparse::SparseBatchNorm(out));
  }
}

SparseTensor ResBlockImpl::forward(const SparseTensor& x) {
  const SparseTensor inner = bn1_->forward_relu(conv1_->forward(x));
  const torch::Tensor skip =
      shortcut_ ? shortcut_bn_->forward(shortcut_->forward(x).features) : x.features;
  return x.Replace(bn2_->forward_relu(conv2_->forward(inner).features, skip));
}

MinkUNetImpl::MinkUNetImpl(const std::vector<int64_t>& planes,
                           const std::vector<int64_t>& num_layer) {
  const std::vector<int64_t> cs(planes.begin() + 1, planes.end());
  input1_ = register_module("input1", sparse::SubMConv(planes[0], cs[0], Kernel{3, 3, 3}));
  input_bn1_ = register_module("input_bn1", sparse::SparseBatchNorm(cs[0]));
  input2_ = register_module("input2", sparse::SubMConv(cs[0], cs[0], Kernel{3, 3, 3}));
  input_bn2_ = register_module("input_bn2", sparse::SparseBatchNorm(cs[0]));
  for (int s = 1; s <= 4; ++s) {
    const std::string name = "stage" + std::to_string(s);
    Level level;
    level.down = register_module(name + "_down",
                                 sparse::SparseDownConv(cs[s - 1], cs[s - 1], Kernel{2, 2, 2}));
    level.down_bn = register_module(name + "_down_bn", sparse::SparseBatchNorm(cs[s - 1]));
    down_.push_back(level);
    torch::nn::ModuleList blocks;
    for (int64_t b = 0; b < num_layer[s - 1]; ++b)
      blocks->push_back(ResBlock(b == 0 ? cs[s - 1] : cs[s], cs[s]));
    encoder_blocks_.push_back(register_module(name + "_blocks", blocks));
  }
  for (int s = 1; s <= 4; ++s) {
    const std::string name = "up" + std::to_string(s);
    const int64_t in = cs[s + 3], out = cs[s + 4], skip = cs[4 - s];
    UpLevel level;
    level.up = register_module(name + "_up", sparse::SparseInverseConv(in, out, Kernel{2, 2, 2}));
    level.up_bn = register_module(name + "_up_bn", sparse::SparseBatchNorm(out));
    up_.push_back(level);
    torch::nn::ModuleList blocks;
    for (int64_t b = 0; b < num_layer[s + 3]; ++b)
      blocks->push_back(ResBlock(b == 0 ? out + skip : out, out));
    decoder_blocks_.push_back(register_module(name + "_blocks", blocks));
  }
}

SparseTensor MinkUNetImpl::Blocks(torch::nn::ModuleList& blocks, SparseTensor x) {
  for (const auto& block : *blocks) x = block->as<ResBlock>()->forward(x);
  return x;
}

SparseTensor MinkUNetImpl::forward(const SparseTensor& x) {
  std::vector<SparseTensor> skips;  // L0 … L3: the fine side of every Down
  SparseTensor y =
      input_bn2_->forward_relu(input2_->forward(input_bn1_->forward_relu(input1_->forward(x))));
  for (std::size_t s = 0; s < 4; ++s) {
    skips.push_back(y);
    y = Blocks(encoder_blocks_[s], down_[s].down_bn->forward_relu(down_[s].down->forward(y)));
  }
  for (std::size_t s = 0; s < 4; ++s) {
    const SparseTensor& skip = skips[3 - s];
    const SparseTensor up = up_[s].up_bn->forward_relu(up_[s].up->forward(y, skip));
    y = Blocks(decoder_blocks_[s], skip.Replace(torch::cat({up.features, skip.features}, 1)));
  }
  return y;
}

}  // namespace teflow::plugins::deltaflow
