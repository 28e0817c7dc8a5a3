#include "delta_scheme.hpp"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include <cmath>

#include "teflow/core/error.hpp"
#include "teflow/geometry/voxel.hpp"

namespace teflow::sparse {

DeltaVoxels ComputeDelta(const EncodedFrame& next,
                         const std::vector<EncodedFrame>& frames,
                         double decay) {
  RECORD_FUNCTION("teflow::delta", std::vector<c10::IValue>());
  if (frames.empty()) throw ShapeError("Δ scheme: needs at least frame t besides t+1");
  const torch::Device device = next.voxel_features.device();
  VoxelIndex index;
  int64_t size = 0;
  std::vector<torch::Tensor> union_coords;
  // Rows of `c` [V, 3] in the union, adding the voxels it does not have yet.
  const auto rows_of = [&](const torch::Tensor& c) {
    const torch::Tensor keys = VoxelIndex::Pack(c);
    const int64_t* k = keys.data_ptr<int64_t>();
    torch::Tensor rows = torch::empty({c.size(0)}, torch::kInt64);
    int64_t* r = rows.data_ptr<int64_t>();
    std::vector<int64_t> fresh;
    for (int64_t i = 0; i < c.size(0); ++i) {
      r[i] = index.Insert(k[i], size);
      if (r[i] == size) {
        fresh.push_back(i);
        ++size;
      }
    }
    if (!fresh.empty())
      union_coords.push_back(c.index_select(0, torch::tensor(fresh, torch::kInt64)));
    return rows.to(device);
  };
  const torch::Tensor next_rows = rows_of(next.voxel_coords);
  DeltaVoxels out;
  for (const EncodedFrame& f : frames) out.frame_rows.push_back(rows_of(f.voxel_coords));
  const int64_t c = next.voxel_features.size(1);
  const auto opts = next.voxel_features.options();
  double weight_sum = 0;
  torch::Tensor past = torch::zeros({size, c}, opts);
  for (std::size_t tau = 0; tau < frames.size(); ++tau) {
    const double w = std::pow(decay, static_cast<double>(tau));
    weight_sum += w;
    past = past.index_add(0, out.frame_rows[tau], frames[tau].voxel_features * w);
  }
  const torch::Tensor f1 =
      torch::zeros({size, c}, opts).index_copy(0, next_rows, next.voxel_features);
  out.features = (f1 * weight_sum - past) / static_cast<double>(frames.size());
  out.coords =
      union_coords.empty() ? torch::zeros({0, 3}, torch::kInt32) : torch::cat(union_coords);
  return out;
}

}  // namespace teflow::sparse
