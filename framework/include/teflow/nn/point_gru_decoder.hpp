// teflow/nn/point_gru_decoder.hpp — DeFlow's per-point GRU decoder (reference
// networks-losses-training.md §3, OpenSceneFlow's ConvGRUDecoder), shared by backbone/deflow and
// backbone/semanticflow (whose MaskConvGRUDecoder is the same decoder plus a mask head).
//
// For M kept points of frame t with P = F·C trunk channels (teflow/nn/dense_pillars.hpp):
//   h₀ = [images; grid]                       [M, 2P]  the frames' pseudo-images and the U-Net's
//                                                      output at the point's pillar
//   x  = Linear(3 → P)(offsets)               [M, P]   the point minus its pillar's centre
//   num_iters GRU steps (W: Linear(3P → 2P) with bias, the reference's 1×1 Conv1d):
//     z = σ(W_z [h; x]),  r = σ(W_r [h; x]),  q = tanh(W_q [r ⊙ h; x]),  h ← (1 − z) ⊙ h + z ⊙ q
//   State() = [h; x]                          [M, 3P]  float32
//   Flow(state) = Linear(P/2 → 3)(GELU(Linear(3P → P/2)(state)))   [M, 3] residual flow
// The layers are registered on the owning module under the names offset_encoder, update, reset,
// candidate, hidden and output (DeFlow's checkpoints keep their keys).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/types.h>

#include <cstdint>

#include "teflow/core/export.hpp"
#include "teflow/nn/dense_pillars.hpp"

namespace teflow::sparse {

class TEFLOW_API PointGruDecoder {
 public:
  /// Registers the decoder's layers on `owner` for `channels` = P trunk channels (P even).
  PointGruDecoder(torch::nn::Module& owner, int64_t channels, int64_t num_iters);
  /// [M, 3P] float32: [h; x] after num_iters GRU steps.
  torch::Tensor State(const DensePillarPoints& points);
  /// [M, 3] float32 residual flow from State().
  torch::Tensor Flow(const torch::Tensor& state);
  int64_t state_channels() const { return 3 * channels_; }

 private:
  int64_t channels_, num_iters_;
  torch::nn::Linear offset_encoder_{nullptr}, update_{nullptr}, reset_{nullptr},
      candidate_{nullptr}, hidden_{nullptr}, output_{nullptr};
};

}  // namespace teflow::sparse
