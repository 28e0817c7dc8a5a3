#include "teflow/nn/pillar_feature_net.hpp"

#include <ATen/Parallel.h>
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
  return std::move(forward_frames({points}).front());
}

namespace {

// One frame's voxels and its kept points (those inside the grid): their rows in the frame and
// their voxel rows.
struct FrameInputs {
  torch::Tensor points;  // [N, 3] float32 CPU, contiguous
  Voxelization voxels;
  torch::Tensor kept;        // [M] int64
  torch::Tensor kept_voxel;  // [M] int64
};

FrameInputs VoxeliseFrame(const torch::Tensor& points, const VoxelGrid& grid) {
  FrameInputs f;
  f.points = points.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  f.voxels = Voxelize(f.points, grid.voxel_size, grid.min, grid.shape);
  const int64_t n = f.points.size(0);
  const int64_t* pv = f.voxels.point_voxel.data_ptr<int64_t>();
  int64_t m = 0;
  for (int64_t i = 0; i < n; ++i) m += pv[i] >= 0 ? 1 : 0;
  f.kept = torch::empty({m}, torch::kInt64);
  f.kept_voxel = torch::empty({m}, torch::kInt64);
  int64_t* kept = f.kept.data_ptr<int64_t>();
  int64_t* kept_voxel = f.kept_voxel.data_ptr<int64_t>();
  for (int64_t i = 0, r = 0; i < n; ++i) {
    if (pv[i] < 0) continue;
    kept[r] = i;
    kept_voxel[r++] = pv[i];
  }
  return f;
}

// The 9-d inputs of a frame's kept points into input [M, 9] float32: [x, y, z, p − voxel mean,
// p − voxel centre], the mean and the centre in float64 (the mean summed in row order).
void WriteInputs(const FrameInputs& f, const VoxelGrid& grid, float* input) {
  const float* p = f.points.data_ptr<float>();
  const int64_t nv = f.voxels.coords.size(0), m = f.kept.size(0);
  const int64_t* kept = f.kept.data_ptr<int64_t>();
  const int64_t* kept_voxel = f.kept_voxel.data_ptr<int64_t>();
  const int64_t* counts = f.voxels.counts.data_ptr<int64_t>();
  const int32_t* coords = f.voxels.coords.data_ptr<int32_t>();
  std::vector<double> mean(static_cast<std::size_t>(nv * 3), 0.0);
  for (int64_t r = 0; r < m; ++r)
    for (int a = 0; a < 3; ++a)
      mean[kept_voxel[r] * 3 + a] += static_cast<double>(p[kept[r] * 3 + a]);
  for (int64_t v = 0; v < nv; ++v)
    for (int a = 0; a < 3; ++a)
      mean[v * 3 + a] /= static_cast<double>(std::max<int64_t>(counts[v], 1));
  for (int64_t r = 0; r < m; ++r) {
    const int64_t v = kept_voxel[r];
    float* row = input + r * 9;
    for (int a = 0; a < 3; ++a) {
      const auto x = static_cast<double>(p[kept[r] * 3 + a]);
      const double centre = static_cast<double>(coords[v * 3 + a]) * grid.voxel_size[a] +
                            grid.min[a] + grid.voxel_size[a] / 2;
      row[a] = static_cast<float>(x);
      row[3 + a] = static_cast<float>(x - mean[v * 3 + a]);
      row[6 + a] = static_cast<float>(x - centre);
    }
  }
}

// The mean of each voxel's point features: voxel_features[v] = inv_count[v] · Σ_{r: voxel(r) = v}
// features[r]; features [M, C] float32 CPU, voxel [M] int64 (rows of one frame map to that frame's
// voxels, `frame_rows`/`frame_voxels` give each frame's first row and first voxel, so frames sum
// in parallel), inv_count [V, 1] float32. Backward: d features[r] = inv_count[v(r)]·d voxel[v(r)].
// (LibTorch 1.13's CPU index_add took ~9 ms for the cpu step's 160k rows, this loop ~0.5 ms.)
class VoxelMeanFunction : public torch::autograd::Function<VoxelMeanFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& features_in,
                               const torch::Tensor& voxel,
                               const torch::Tensor& inv_count,
                               std::vector<int64_t> frame_rows,
                               std::vector<int64_t> frame_voxels) {
    const torch::Tensor features = features_in.contiguous();
    const int64_t c = features.size(1), nv = inv_count.size(0);
    torch::Tensor out = torch::zeros({nv, c}, features.options());
    const float* f = features.data_ptr<float>();
    const int64_t* vox = voxel.data_ptr<int64_t>();
    const float* inv = inv_count.data_ptr<float>();
    float* o = out.data_ptr<float>();
    const auto frames = static_cast<int64_t>(frame_rows.size()) - 1;
    at::parallel_for(0, frames, 1, [&](int64_t f0, int64_t f1) {
      for (int64_t k = f0; k < f1; ++k) {
        for (int64_t r = frame_rows[k]; r < frame_rows[k + 1]; ++r) {
          float* row = o + vox[r] * c;
          const float* src = f + r * c;
          for (int64_t j = 0; j < c; ++j) row[j] += src[j];
        }
        for (int64_t v = frame_voxels[k]; v < frame_voxels[k + 1]; ++v)
          for (int64_t j = 0; j < c; ++j) o[v * c + j] *= inv[v];
      }
    });
    ctx->save_for_backward({voxel, inv_count});
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor scaled = (grad_outputs[0] * saved[1]).contiguous();
    return {scaled.index_select(0, saved[0]),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor()};
  }
};

}  // namespace

std::vector<EncodedFrame> PillarFeatureNetImpl::forward_frames(
    const std::vector<torch::Tensor>& frames) {
  RECORD_FUNCTION("teflow::pillar_feature_net", std::vector<c10::IValue>());
  const torch::Device device = linear->weight.device();
  const auto count = static_cast<int64_t>(frames.size());
  std::vector<FrameInputs> parts(frames.size());
  // Frames in parallel: each voxelisation is a sequential hash-table pass.
  at::parallel_for(0, count, 1, [&](int64_t f0, int64_t f1) {
    for (int64_t f = f0; f < f1; ++f) parts[f] = VoxeliseFrame(frames[f], grid_);
  });
  std::vector<int64_t> rows(frames.size()), first_row(frames.size()), first_voxel(frames.size());
  int64_t total_rows = 0, total_voxels = 0;
  for (int64_t f = 0; f < count; ++f) {
    rows[f] = parts[f].kept.size(0);
    first_row[f] = total_rows;
    first_voxel[f] = total_voxels;
    total_rows += rows[f];
    total_voxels += parts[f].voxels.coords.size(0);
  }
  torch::Tensor input = torch::empty({total_rows, 9}, torch::kFloat32);
  torch::Tensor voxel_of_row = torch::empty({total_rows}, torch::kInt64);  // over all frames
  torch::Tensor inv_count = torch::empty({total_voxels, 1}, torch::kFloat32);
  at::parallel_for(0, count, 1, [&](int64_t f0, int64_t f1) {
    for (int64_t f = f0; f < f1; ++f) {
      WriteInputs(parts[f], grid_, input.data_ptr<float>() + first_row[f] * 9);
      const int64_t* kv = parts[f].kept_voxel.data_ptr<int64_t>();
      int64_t* out = voxel_of_row.data_ptr<int64_t>() + first_row[f];
      for (int64_t r = 0; r < rows[f]; ++r) out[r] = kv[r] + first_voxel[f];
      const int64_t* counts = parts[f].voxels.counts.data_ptr<int64_t>();
      float* inv = inv_count.data_ptr<float>() + first_voxel[f];
      for (int64_t v = 0; v < parts[f].voxels.counts.size(0); ++v)
        inv[v] = static_cast<float>(1.0 / static_cast<double>(std::max<int64_t>(counts[v], 1)));
    }
  });
  const torch::Tensor features =
      norm->forward_relu_segments(linear->forward(input.to(device)), rows);
  torch::Tensor voxel_features;
  if (features.device().is_cpu() && features.scalar_type() == torch::kFloat) {
    std::vector<int64_t> frame_rows(first_row), frame_voxels(first_voxel);
    frame_rows.push_back(total_rows);
    frame_voxels.push_back(total_voxels);
    voxel_features =
        VoxelMeanFunction::apply(features, voxel_of_row, inv_count, frame_rows, frame_voxels);
  } else {
    voxel_features = torch::zeros({total_voxels, features.size(1)}, features.options())
                         .index_add(0, voxel_of_row.to(device), features) *
                     inv_count.to(device, features.scalar_type());
  }
  // One split per output (its backward joins every frame's gradient in one buffer; a narrow view
  // per frame would add a zero-padded full-size gradient per frame).
  std::vector<int64_t> voxels(frames.size());
  for (int64_t f = 0; f < count; ++f) voxels[f] = parts[f].voxels.coords.size(0);
  const std::vector<torch::Tensor> point_parts = torch::split_with_sizes(features, rows);
  const std::vector<torch::Tensor> voxel_parts = torch::split_with_sizes(voxel_features, voxels);
  std::vector<EncodedFrame> out(frames.size());
  for (int64_t f = 0; f < count; ++f) {
    EncodedFrame& e = out[f];
    e.voxel_coords = parts[f].voxels.coords;
    e.kept = parts[f].kept;
    e.kept_voxel = parts[f].kept_voxel.to(device);
    e.point_features = point_parts[f];
    e.voxel_features = voxel_parts[f];
  }
  return out;
}

}  // namespace teflow::sparse
