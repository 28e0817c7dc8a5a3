#include "teflow/nn/point_gru_decoder.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow::sparse {

PointGruDecoder::PointGruDecoder(torch::nn::Module& owner, int64_t channels, int64_t num_iters)
    : channels_(channels), num_iters_(num_iters) {
  if (channels < 2 || channels % 2 != 0 || num_iters < 1) {
    throw ConfigError("PointGruDecoder: " + std::to_string(channels) + " channels and " +
                      std::to_string(num_iters) +
                      " GRU steps; the decoder needs an even channel count >= 2 and >= 1 step");
  }
  const int64_t p = channels;
  offset_encoder_ = owner.register_module("offset_encoder", torch::nn::Linear(3, p));
  update_ = owner.register_module("update", torch::nn::Linear(3 * p, 2 * p));
  reset_ = owner.register_module("reset", torch::nn::Linear(3 * p, 2 * p));
  candidate_ = owner.register_module("candidate", torch::nn::Linear(3 * p, 2 * p));
  hidden_ = owner.register_module("hidden", torch::nn::Linear(3 * p, p / 2));
  output_ = owner.register_module("output", torch::nn::Linear(p / 2, 3));
}

torch::Tensor PointGruDecoder::State(const DensePillarPoints& points) {
  const torch::Tensor x = offset_encoder_(points.offsets);
  torch::Tensor h = torch::cat({points.images, points.grid}, 1);
  for (int64_t i = 0; i < num_iters_; ++i) {
    const torch::Tensor hx = torch::cat({h, x}, 1);
    const torch::Tensor z = torch::sigmoid(update_(hx));
    const torch::Tensor r = torch::sigmoid(reset_(hx));
    const torch::Tensor q = torch::tanh(candidate_(torch::cat({r * h, x}, 1)));
    h = (1 - z) * h + z * q;
  }
  return torch::cat({h, x}, 1);
}

torch::Tensor PointGruDecoder::Flow(const torch::Tensor& state) {
  return output_(torch::gelu(hidden_(state)));
}

}  // namespace teflow::sparse
