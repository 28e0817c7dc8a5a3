// teflow/nn/pillar_unet.hpp — the dense pillar U-Net shared by FastFlow3D, DeFlow and VoteFlow
// (OpenSceneFlow's FastFlow3DUNet, and its three-frame version that DeFlow++ uses; reference
// networks-losses-training.md §3), and the pseudo-image scatter / gather around it.
//
// Input: one pseudo-image per frame, each [B, C, H, W] float32 (C = in_channels, the pillar
// feature net's width; H, W divisible by 8). One encoder, its weights shared by the frames:
//   stage k (k = 1, 2, 3) = ConvNormGelu(3×3, stride 2) then depths[k]−1 × ConvNormGelu(3×3, 1)
//   to widths[k] channels; ConvNormGelu = Conv2d (bias) → BatchNorm2d (eps 1e-5, momentum 0.1;
//   skipped when the output is 1×1, as in the reference) → GELU (erf form).
// The frames' outputs are concatenated per level (frame order as given): B* (the inputs, F·C
// channels, H), F* (F·w1, H/2), L* (F·w2, H/4), R* (F·w3, H/8), F = number of frames. Decoder:
//   S = UpsampleSkip(F·w3 → F·w2)(R*, L*), T = UpsampleSkip(F·w2 → F·w1)(S, F*),
//   U = UpsampleSkip(F·w1 → F·C)(T, B*), V = Conv2d 3×3 (F·C → F·C)(U)   → [B, F·C, H, W],
// where UpsampleSkip(c_in → c)(a, b) = Conv3×3(c→c)(Conv3×3(2c→c)([up2(Conv1×1(c_in→c)(a));
// Conv1×1(c→c)(b)])), up2 = bilinear ×2 with align_corners false; every convolution has a bias,
// the decoder has no norm and no activation. Weights: LibTorch's defaults (PyTorch's).
// At the reference defaults (F = 2, C = 32, widths 64/128/256, depths 4/6/6) the block has
// 6,810,944 parameters, at F = 3 10,083,552 (both counted on the reference's own module).
// Memory format: every layer runs channels-last (NHWC in memory; the images are converted on
// entry, a no-op for ScatterPseudoImage's) and the output [B, F·C, H, W] is channels-last too:
// the same values and shape, with much faster convolutions on these few channels than NCHW
// (bench/RESULTS.md).
#pragma once

#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include <array>
#include <cstdint>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow::sparse {

/// Conv2d (bias) → BatchNorm2d (skipped on a 1×1 output) → GELU.
class TEFLOW_API ConvNormGeluImpl : public torch::nn::Module {
 public:
  ConvNormGeluImpl(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding);
  torch::Tensor forward(const torch::Tensor& x);  ///< [B, in, H, W] → [B, out, H', W']
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d norm{nullptr};
};
TORCH_MODULE(ConvNormGelu);

/// The decoder block: a (coarse, channels_in) upsampled onto b (fine, channels) — header above.
class TEFLOW_API UpsampleSkipImpl : public torch::nn::Module {
 public:
  UpsampleSkipImpl(int64_t channels_in, int64_t channels);
  /// a [B, channels_in, h, w], b [B, channels, 2h, 2w] → [B, channels, 2h, 2w]
  torch::Tensor forward(const torch::Tensor& a, const torch::Tensor& b);
  torch::nn::Conv2d reduce{nullptr}, lateral{nullptr}, merge{nullptr}, refine{nullptr};
};
TORCH_MODULE(UpsampleSkip);

struct TEFLOW_API PillarUNetOptions {
  int64_t frames = 2;        ///< pseudo-images per sample (2 or 3 in the references)
  int64_t in_channels = 32;  ///< channels of each pseudo-image
  std::array<int64_t, 3> widths = {64, 128, 256};  ///< encoder stage widths
  std::array<int64_t, 3> depths = {4, 6, 6};       ///< convolutions per stage, the first strided
};

class TEFLOW_API PillarUNetImpl : public torch::nn::Module {
 public:
  explicit PillarUNetImpl(const PillarUNetOptions& options = {});
  /// images: `frames` tensors [B, in_channels, H, W] (H, W divisible by 8) → [B, F·C, H, W].
  /// A wrong count, channel number or size throws teflow::Error naming it.
  torch::Tensor forward(const std::vector<torch::Tensor>& images);
  int64_t output_channels() const { return options_.frames * options_.in_channels; }
  torch::nn::ModuleList encoder{nullptr};  ///< three Sequential stages of ConvNormGelu
  UpsampleSkip decode_r{nullptr}, decode_l{nullptr}, decode_f{nullptr};
  torch::nn::Conv2d output{nullptr};

 private:
  PillarUNetOptions options_;
};
TORCH_MODULE(PillarUNet);

/// Pillar features [V, C] at pillar coordinates [V, ≥ 2] int (column 0 = x, 1 = y, as the voxel
/// grid writes them) scattered into a pseudo-image [C, ny, nx] (row y, column x; empty pillars 0;
/// a coordinate outside the grid or a repeated pillar throws teflow::Error). Differentiable in
/// the features. The image's memory is channels-last ([ny, nx, C] in memory, strides (1, nx·C,
/// C)), the layout the U-Net runs in.
TEFLOW_API torch::Tensor ScatterPseudoImage(const torch::Tensor& features,
                                            const torch::Tensor& coords,
                                            int64_t ny,
                                            int64_t nx);

/// The pseudo-image's values [C, ny, nx] at pillar coordinates [M, ≥ 2] (x, y) → [M, C].
/// Differentiable in the image; a coordinate outside the grid throws teflow::Error.
TEFLOW_API torch::Tensor GatherPseudoImage(const torch::Tensor& image, const torch::Tensor& coords);

/// GatherPseudoImage for every image of a batch [B, C, ny, nx] at once: coords[s] [M_s, ≥ 2]
/// (x, y) of image s → [M_s, C] each. One index over the batch read as [B·ny·nx, C], so that a
/// channels-last batch (the U-Net's) is read in place and its gradient comes back channels-last,
/// with no per-image slice (whose backward writes a full NCHW zero image per slice).
TEFLOW_API std::vector<torch::Tensor> GatherPseudoImages(const torch::Tensor& images,
                                                         const std::vector<torch::Tensor>& coords);

}  // namespace teflow::sparse
