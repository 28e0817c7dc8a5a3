// The dense pillar U-Net and the pseudo-image scatter / gather (teflow/nn/pillar_unet.hpp).
#include "teflow/nn/pillar_unet.hpp"

#include <torch/nn/functional/activation.h>
#include <torch/nn/functional/upsampling.h>
#include <torch/torch.h>

#include <string>

#include "teflow/core/error.hpp"

namespace teflow::sparse {

namespace {

namespace F = torch::nn::functional;

torch::nn::Conv2d Conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(true));
}

/// Row-major pillar index y·nx + x of coords [M, ≥ 2] (x, y), checked against the grid.
torch::Tensor PixelIndex(const torch::Tensor& coords, int64_t ny, int64_t nx, const char* what) {
  if (coords.dim() != 2 || coords.size(1) < 2)
    throw Error(std::string(what) + ": pillar coordinates must be [M, >= 2] (x, y), got " +
                c10::str(coords.sizes()));
  const torch::Tensor x = coords.select(1, 0).to(torch::kLong);
  const torch::Tensor y = coords.select(1, 1).to(torch::kLong);
  if (((x < 0) | (x >= nx) | (y < 0) | (y >= ny)).any().item<bool>())
    throw Error(std::string(what) + ": a pillar coordinate lies outside the " + std::to_string(nx) +
                " x " + std::to_string(ny) + " grid");
  return y * nx + x;
}

}  // namespace

ConvNormGeluImpl::ConvNormGeluImpl(
    int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding) {
  conv = register_module("conv", Conv(in, out, kernel, stride, padding));
  norm = register_module("norm", torch::nn::BatchNorm2d(out));
}

torch::Tensor ConvNormGeluImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = conv(x);
  // The reference skips the norm where a 1×1 output leaves one value per channel and sample.
  if (!(y.size(2) == 1 && y.size(3) == 1)) y = norm(y);
  return torch::gelu(y);
}

UpsampleSkipImpl::UpsampleSkipImpl(int64_t channels_in, int64_t channels) {
  reduce = register_module("reduce", Conv(channels_in, channels, 1, 1, 0));
  lateral = register_module("lateral", Conv(channels, channels, 1, 1, 0));
  merge = register_module("merge", Conv(2 * channels, channels, 3, 1, 1));
  refine = register_module("refine", Conv(channels, channels, 3, 1, 1));
}

torch::Tensor UpsampleSkipImpl::forward(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor up = F::interpolate(reduce(a),
                                          F::InterpolateFuncOptions()
                                              .scale_factor(std::vector<double>{2.0, 2.0})
                                              .mode(torch::kBilinear)
                                              .align_corners(false));
  return refine(merge(torch::cat({up, lateral(b)}, 1)));
}

PillarUNetImpl::PillarUNetImpl(const PillarUNetOptions& options) : options_(options) {
  if (options.frames < 1 || options.in_channels < 1)
    throw Error("PillarUNet: frames and in_channels must be >= 1, got " +
                std::to_string(options.frames) + " and " + std::to_string(options.in_channels));
  encoder = register_module("encoder", torch::nn::ModuleList());
  int64_t in = options.in_channels;
  for (int k = 0; k < 3; ++k) {
    if (options.widths[k] < 1 || options.depths[k] < 1)
      throw Error("PillarUNet: stage " + std::to_string(k + 1) +
                  " needs a width and a depth >= 1, got " + std::to_string(options.widths[k]) +
                  " and " + std::to_string(options.depths[k]));
    torch::nn::Sequential stage;
    stage->push_back(ConvNormGelu(in, options.widths[k], 3, 2, 1));
    for (int64_t d = 1; d < options.depths[k]; ++d)
      stage->push_back(ConvNormGelu(options.widths[k], options.widths[k], 3, 1, 1));
    encoder->push_back(stage);
    in = options.widths[k];
  }
  const int64_t f = options.frames;
  const auto& w = options.widths;
  decode_r = register_module("decode_r", UpsampleSkip(f * w[2], f * w[1]));
  decode_l = register_module("decode_l", UpsampleSkip(f * w[1], f * w[0]));
  decode_f = register_module("decode_f", UpsampleSkip(f * w[0], f * options.in_channels));
  output = register_module("output", Conv(output_channels(), output_channels(), 3, 1, 1));
}

torch::Tensor PillarUNetImpl::forward(const std::vector<torch::Tensor>& images) {
  if (static_cast<int64_t>(images.size()) != options_.frames)
    throw Error("PillarUNet: expected " + std::to_string(options_.frames) + " pseudo-images, got " +
                std::to_string(images.size()));
  const torch::Tensor& first = images.front();
  for (size_t i = 0; i < images.size(); ++i) {
    const torch::Tensor& im = images[i];
    if (im.dim() != 4 || im.size(1) != options_.in_channels || im.sizes() != first.sizes() ||
        im.size(2) % 8 != 0 || im.size(3) % 8 != 0)
      throw Error("PillarUNet: pseudo-image " + std::to_string(i) + " is " + c10::str(im.sizes()) +
                  "; every image must be [B, " + std::to_string(options_.in_channels) +
                  ", H, W] with the same B, H, W, and H, W divisible by 8");
  }
  // Each level of every frame through the shared encoder, concatenated in the frames' order.
  std::array<std::vector<torch::Tensor>, 4> levels;  // B, F, L, R
  for (const torch::Tensor& im : images) {
    // Channels-last (NHWC) through every layer: oneDNN's convolutions and their backward are
    // much faster on these few-channel images than on NCHW (bench/RESULTS.md); the batch norm,
    // GELU, bilinear upsampling and concatenation keep the format, and the output is returned
    // in it (its values and shape are the same; GatherPseudoImage(s) read either layout).
    torch::Tensor x = im.contiguous(torch::MemoryFormat::ChannelsLast);
    levels[0].push_back(x);
    for (size_t k = 0; k < 3; ++k) {
      x = encoder[k]->as<torch::nn::Sequential>()->forward(x);
      levels[k + 1].push_back(x);
    }
  }
  const torch::Tensor b_star = torch::cat(levels[0], 1), f_star = torch::cat(levels[1], 1),
                      l_star = torch::cat(levels[2], 1), r_star = torch::cat(levels[3], 1);
  const torch::Tensor s = decode_r(r_star, l_star);
  const torch::Tensor t = decode_l(s, f_star);
  const torch::Tensor u = decode_f(t, b_star);
  return output(u);
}

torch::Tensor ScatterPseudoImage(const torch::Tensor& features,
                                 const torch::Tensor& coords,
                                 int64_t ny,
                                 int64_t nx) {
  if (features.dim() != 2 || features.size(0) != coords.size(0))
    throw Error(
        "ScatterPseudoImage: features must be [V, C] with one row per pillar coordinate, got " +
        c10::str(features.sizes()) + " for coordinates " + c10::str(coords.sizes()));
  const torch::Tensor index =
      PixelIndex(coords, ny, nx, "ScatterPseudoImage").to(features.device());
  if (index.numel() > 0 && std::get<0>(at::_unique(index)).numel() != index.numel())
    throw Error("ScatterPseudoImage: a pillar appears twice in the coordinates");
  const torch::Tensor canvas = torch::zeros({ny * nx, features.size(1)}, features.options());
  return canvas.index_copy(0, index, features).view({ny, nx, features.size(1)}).permute({2, 0, 1});
}

torch::Tensor GatherPseudoImage(const torch::Tensor& image, const torch::Tensor& coords) {
  if (image.dim() != 3)
    throw Error("GatherPseudoImage: the image must be [C, ny, nx], got " + c10::str(image.sizes()));
  const int64_t c = image.size(0), ny = image.size(1), nx = image.size(2);
  const torch::Tensor index = PixelIndex(coords, ny, nx, "GatherPseudoImage").to(image.device());
  return image.permute({1, 2, 0}).reshape({ny * nx, c}).index_select(0, index);
}

std::vector<torch::Tensor> GatherPseudoImages(const torch::Tensor& images,
                                              const std::vector<torch::Tensor>& coords) {
  if (images.dim() != 4 || images.size(0) != static_cast<int64_t>(coords.size()))
    throw Error(
        "GatherPseudoImages: the images must be [B, C, ny, nx] with one coordinate list "
        "per image, got " +
        c10::str(images.sizes()) + " and " + std::to_string(coords.size()) + " lists");
  const int64_t c = images.size(1), ny = images.size(2), nx = images.size(3);
  std::vector<torch::Tensor> index;
  std::vector<int64_t> rows;
  for (std::size_t s = 0; s < coords.size(); ++s) {
    index.push_back(PixelIndex(coords[s], ny, nx, "GatherPseudoImages").to(images.device()) +
                    static_cast<int64_t>(s) * ny * nx);
    rows.push_back(index.back().size(0));
  }
  const torch::Tensor all = images.permute({0, 2, 3, 1})
                                .reshape({images.size(0) * ny * nx, c})
                                .index_select(0, torch::cat(index));
  return all.split_with_sizes(rows, 0);
}

}  // namespace teflow::sparse
