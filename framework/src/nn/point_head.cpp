#include "teflow/nn/point_head.hpp"

#include <torch/torch.h>

#include "teflow/nn/pillar_feature_net.hpp"

namespace teflow::sparse {

PointHeadImpl::PointHeadImpl(int64_t voxel_channels, int64_t point_channels) {
  const int64_t c = voxel_channels + point_channels;
  hidden = register_module("hidden", XavierLinear(c, c));
  norm = register_module("norm", SparseBatchNorm(c));
  output = register_module("output", XavierLinear(c, 3));
}

torch::Tensor PointHeadImpl::forward(const torch::Tensor& voxel_features, const torch::Tensor& point_features) {
  return output->forward(torch::relu(norm->forward(hidden->forward(torch::cat({voxel_features, point_features}, 1)))));
}

}  // namespace teflow::sparse
