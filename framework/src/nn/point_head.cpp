#include "teflow/nn/point_head.hpp"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include "teflow/nn/pillar_feature_net.hpp"

namespace teflow::sparse {

PointHeadImpl::PointHeadImpl(int64_t voxel_channels, int64_t point_channels) {
  const int64_t c = voxel_channels + point_channels;
  hidden = register_module("hidden", XavierLinear(c, c));
  norm = register_module("norm",
                         SparseBatchNorm(c, /*eps=*/1e-5, /*momentum=*/0.1, /*per_window=*/true));
  output = register_module("output", XavierLinear(c, 3));
}

torch::Tensor PointHeadImpl::forward(const torch::Tensor& voxel_features,
                                     const torch::Tensor& point_features) {
  return output->forward(
      norm->forward_relu(hidden->forward(torch::cat({voxel_features, point_features}, 1))));
}

std::vector<torch::Tensor> PointHeadImpl::Residuals(const torch::Tensor& features,
                                                    const std::vector<EncodedFrame>& targets,
                                                    const std::vector<torch::Tensor>& rows,
                                                    const Batch& batch) {
  RECORD_FUNCTION("teflow::point_head", std::vector<c10::IValue>());
  const auto options = hidden->weight.options();
  std::vector<torch::Tensor> flow(batch.size());
  for (std::size_t s = 0; s < batch.size(); ++s) {
    torch::Tensor residual = torch::zeros({batch.windows[s].points.size(0), 3}, options);
    if (features.defined() && targets[s].kept.numel() > 0) {
      const torch::Tensor kept =
          forward(features.index_select(0, rows[s]), targets[s].point_features);
      residual = residual.index_copy(0, targets[s].kept.to(options.device()), kept);
    }
    flow[s] = residual;
  }
  return flow;
}

}  // namespace teflow::sparse
