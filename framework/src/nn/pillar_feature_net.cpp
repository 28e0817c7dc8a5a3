#include "teflow/nn/pillar_feature_net.hpp"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include "teflow/geometry/voxel.hpp"

namespace teflow::sparse {

torch::nn::Linear XavierLinear(int64_t in, int64_t out, bool bias) {
  torch::nn::Linear linear(torch::nn::LinearOptions(in, out).bias(bias));
  torch::nn::init::xavier_uniform_(linear->weight);
  if (bias) torch::nn::init::zeros_(linear->bias);
  return linear;
}

PillarFeatureNetImpl::PillarFeatureNetImpl(int64_t channels, VoxelGrid grid) : grid_(grid) {
  linear = register_module("linear", XavierLinear(9, channels, /*bias=*/false));
  norm = register_module(
      "norm", SparseBatchNorm(channels, /*eps=*/1e-3, /*momentum=*/0.01, /*per_window=*/true));
}

EncodedFrame PillarFeatureNetImpl::forward(const torch::Tensor& points) {
  RECORD_FUNCTION("teflow::pillar_feature_net", std::vector<c10::IValue>());
  const torch::Device device = linear->weight.device();
  const torch::Tensor cpu = points.detach().to(torch::kCPU, torch::kFloat32);
  const Voxelization v = Voxelize(cpu, grid_.voxel_size, grid_.min, grid_.shape);
  EncodedFrame out;
  out.voxel_coords = v.coords;
  out.kept = torch::nonzero(v.point_voxel >= 0).flatten();
  const torch::Tensor kept_voxel = v.point_voxel.index_select(0, out.kept);
  const int64_t nv = v.coords.size(0);
  // Voxel means and centres, per kept point (no gradient flows into coordinates).
  const torch::Tensor p = cpu.index_select(0, out.kept).to(torch::kFloat64);
  const torch::Tensor count = v.counts.to(torch::kFloat64).clamp_min(1).unsqueeze(1);
  const torch::Tensor mean =
      torch::zeros({nv, 3}, torch::kFloat64).index_add_(0, kept_voxel, p) / count;
  const torch::Tensor size = torch::tensor(
      {grid_.voxel_size[0], grid_.voxel_size[1], grid_.voxel_size[2]}, torch::kFloat64);
  const torch::Tensor lo =
      torch::tensor({grid_.min[0], grid_.min[1], grid_.min[2]}, torch::kFloat64);
  const torch::Tensor centre = v.coords.to(torch::kFloat64) * size + lo + size / 2;
  const torch::Tensor input =
      torch::cat({p, p - mean.index_select(0, kept_voxel), p - centre.index_select(0, kept_voxel)},
                 1)
          .to(torch::kFloat32);
  out.kept_voxel = kept_voxel.to(device);
  out.point_features = norm->forward_relu(linear->forward(input.to(device)));
  const torch::Tensor inv_count = (1.0 / count).to(torch::kFloat32).to(device);
  out.voxel_features = torch::zeros({nv, out.point_features.size(1)}, out.point_features.options())
                           .index_add(0, out.kept_voxel, out.point_features) *
                       inv_count;
  return out;
}

}  // namespace teflow::sparse
