// The trunk of the dense pillar networks (teflow/nn/dense_pillars.hpp).
#include "teflow/nn/dense_pillars.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <utility>

#include "teflow/core/error.hpp"

namespace teflow::sparse {

DensePillarNetImpl::DensePillarNetImpl(const VoxelGrid& grid,
                                       std::vector<int> frame_offsets,
                                       int64_t channels,
                                       PillarUNetOptions unet_options,
                                       std::string owner)
    : grid_(grid), frame_offsets_(std::move(frame_offsets)), owner_(std::move(owner)) {
  if (grid_.shape[2] != 1)
    throw ConfigError(owner_ +
                      ": voxel_size z must be the whole height of point_cloud_range (pillars, one "
                      "voxel high); the grid has " +
                      std::to_string(grid_.shape[2]) + " voxels along z");
  for (int a = 0; a < 2; ++a)
    if (grid_.shape[a] % 8 != 0)
      throw ConfigError(owner_ + ": the grid has " + std::to_string(grid_.shape[a]) +
                        " pillars along " + "xy"[a] +
                        "; the U-Net's three stride-2 stages need a multiple of 8");
  if (std::count(frame_offsets_.begin(), frame_offsets_.end(), 0) != 1)
    throw ConfigError(owner_ + ": the dense pillar trunk needs frame t (offset 0) once");
  unet_options.frames = static_cast<int64_t>(frame_offsets_.size());
  unet_options.in_channels = channels;
  encoder = register_module("encoder", PillarFeatureNet(channels, grid_));
  // The shared encoder starts Xavier-uniform (DeltaFlow's reference); these references keep
  // PyTorch's default initialisation, which reset_parameters restores.
  encoder->linear->reset_parameters();
  unet = register_module("unet", PillarUNet(unet_options));
}

namespace {

PillarUNetOptions UnetOf(const DensePillarOptions& options) {
  PillarUNetOptions unet;
  for (std::size_t k = 0; k < 3; ++k) {
    unet.widths[k] = options.widths()[k];
    unet.depths[k] = options.depths()[k];
  }
  return unet;
}

}  // namespace

DensePillarNetImpl::DensePillarNetImpl(const DensePillarOptions& options,
                                       std::vector<int> frame_offsets,
                                       std::string owner)
    : DensePillarNetImpl(
          VoxelGrid::FromOptions(options.voxel_size(), options.point_cloud_range(), owner),
          std::move(frame_offsets),
          options.feature_channels(),
          UnetOf(options),
          owner) {}

std::vector<DensePillarPoints> DensePillarNetImpl::forward(const Batch& batch) {
  const torch::Device device = encoder->linear->weight.device();
  const int64_t nx = grid_.shape[0], ny = grid_.shape[1];
  const std::size_t frames = frame_offsets_.size();
  const std::size_t target = static_cast<std::size_t>(
      std::find(frame_offsets_.begin(), frame_offsets_.end(), 0) - frame_offsets_.begin());
  std::vector<torch::Tensor> points;
  for (const Window& win : batch.windows)
    for (int offset : frame_offsets_)
      points.push_back(offset == 0 ? win.points : RequireFrame(win, offset, owner_.c_str()).points);
  const std::vector<EncodedFrame> encoded = encoder->forward_frames(points);
  // images[f]: [B, C, ny, nx] of frame f for every window.
  std::vector<torch::Tensor> images(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    std::vector<torch::Tensor> per_window;
    for (std::size_t s = 0; s < batch.size(); ++s) {
      const EncodedFrame& e = encoded[s * frames + f];
      per_window.push_back(ScatterPseudoImage(e.voxel_features, e.voxel_coords, ny, nx));
    }
    images[f] = torch::stack(per_window);
  }
  const torch::Tensor grid_out = unet->forward(images);
  const auto float_on = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  const torch::Tensor size =
      torch::tensor({grid_.voxel_size[0], grid_.voxel_size[1], grid_.voxel_size[2]}, float_on);
  const torch::Tensor centre =
      torch::tensor({grid_.min[0], grid_.min[1], grid_.min[2]}, float_on) + size / 2;
  std::vector<DensePillarPoints> out(batch.size());
  std::vector<torch::Tensor> pillars;  // [M_s, 3] the target frame's kept pillars, per window
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const EncodedFrame& e = encoded[s * frames + target];
    pillars.push_back(e.voxel_coords.index_select(0, e.kept_voxel.to(e.voxel_coords.device())));
  }
  std::vector<std::vector<torch::Tensor>> at_pillar;  // [frame][window], each frame's image
  for (const torch::Tensor& image : images) at_pillar.push_back(GatherPseudoImages(image, pillars));
  const std::vector<torch::Tensor> grid_at_pillar = GatherPseudoImages(grid_out, pillars);
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const EncodedFrame& e = encoded[s * frames + target];
    const Window& win = batch.windows[s];
    const torch::Tensor& pillar = pillars[s];
    DensePillarPoints& p = out[s];
    p.kept = e.kept.to(device);
    std::vector<torch::Tensor> frames_at_pillar;  // frames in order
    for (const auto& per_window : at_pillar) frames_at_pillar.push_back(per_window[s]);
    p.images = torch::cat(frames_at_pillar, 1);
    p.grid = grid_at_pillar[s];
    p.offsets = win.points.index_select(0, e.kept.to(win.points.device())).to(float_on) -
                (pillar.to(float_on) * size + centre);
    for (std::size_t f = 0; f < frames; ++f) p.frames.push_back(encoded[s * frames + f]);
  }
  return out;
}

std::vector<torch::Tensor> DensePillarNetImpl::Decode(
    const Batch& batch, const std::function<torch::Tensor(const DensePillarPoints&)>& decode) {
  return Decode(
      batch, forward(batch), [&](const DensePillarPoints& p, std::size_t) { return decode(p); });
}

std::vector<torch::Tensor> DensePillarNetImpl::Decode(
    const Batch& batch,
    const std::vector<DensePillarPoints>& points,
    const std::function<torch::Tensor(const DensePillarPoints&, std::size_t)>& decode) {
  const auto options =
      torch::TensorOptions().dtype(torch::kFloat32).device(encoder->linear->weight.device());
  std::vector<torch::Tensor> flow(batch.size());
  for (std::size_t s = 0; s < batch.size(); ++s) {
    flow[s] = torch::zeros({batch.windows[s].points.size(0), 3}, options);
    if (points[s].kept.numel() > 0)
      flow[s] = flow[s].index_copy(0, points[s].kept, decode(points[s], s));
  }
  return flow;
}

}  // namespace teflow::sparse
