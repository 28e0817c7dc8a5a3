// MinkUNet of DeltaFlow (reference networks-losses-training.md §1.3): a sparse 3-D U-Net with
// four strided levels. With cs = planes[1..9]:
//   conv_input  SubM3 planes[0]→cs0, BN, ReLU, SubM3 cs0→cs0, BN, ReLU           (level L0)
//   stage s     Down(cs[s−1]), then num_layer[s−1] Res blocks cs[s−1]→cs[s]→cs[s]   (L1..L4)
//   up s        Up (inverse of stage 5−s's Down) cs[s+3]→cs[s+4], concat [up; skip],
//               num_layer[s+3] Res blocks → cs[s+4]                                   (L3..L0)
// Res(cin→cout) = ReLU(BN(SubM3(ReLU(BN(SubM3(x))))) + shortcut), shortcut = identity or
// BN(SubM1 with bias). Down = strided 2×2×2 conv + BN + ReLU; Up = its inverse + BN + ReLU. All
// convolutions but the 1×1 shortcut have no bias; BN is over the active sites of the whole batch.
// Every BN followed by a ReLU (with the residual add between them in a Res block) is one fused
// function on the CPU (SparseBatchNormImpl::forward_relu).
// Input: a sparse tensor [N, planes[0]] on the Δ sites; output [N, planes[9]] on the same sites.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/sparse_conv.hpp"

namespace teflow::plugins::deltaflow {

class ResBlockImpl : public torch::nn::Module {
 public:
  ResBlockImpl(int64_t in, int64_t out);
  sparse::SparseTensor forward(const sparse::SparseTensor& x);

 private:
  sparse::SubMConv conv1_{nullptr}, conv2_{nullptr}, shortcut_{nullptr};
  sparse::SparseBatchNorm bn1_{nullptr}, bn2_{nullptr}, shortcut_bn_{nullptr};
};
TORCH_MODULE(ResBlock);

class MinkUNetImpl : public torch::nn::Module {
 public:
  /// planes: 10 widths; num_layer: 9 Res-block counts (entries 0–7 used).
  MinkUNetImpl(const std::vector<int64_t>& planes, const std::vector<int64_t>& num_layer);
  sparse::SparseTensor forward(const sparse::SparseTensor& x);

 private:
  struct Level {
    sparse::SparseDownConv down{nullptr};
    sparse::SparseBatchNorm down_bn{nullptr};
  };
  struct UpLevel {
    sparse::SparseInverseConv up{nullptr};
    sparse::SparseBatchNorm up_bn{nullptr};
  };
  sparse::SparseTensor Blocks(torch::nn::ModuleList& blocks, sparse::SparseTensor x);

  sparse::SubMConv input1_{nullptr}, input2_{nullptr};
  sparse::SparseBatchNorm input_bn1_{nullptr}, input_bn2_{nullptr};
  std::vector<Level> down_;
  std::vector<UpLevel> up_;
  std::vector<torch::nn::ModuleList> encoder_blocks_, decoder_blocks_;
};
TORCH_MODULE(MinkUNet);

}  // namespace teflow::plugins::deltaflow
