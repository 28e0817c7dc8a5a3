// Rulebooks of sparse convolutions (semantics in teflow/nn/rulebook.hpp). Sites are packed into
// row-major int64 keys (batch, then the spatial axes) and found through a dense table of the
// level's cells where the grid is small enough (the `cpu` profile's levels), else a VoxelIndex
// hash; the submanifold neighbour search runs in parallel over output rows over half the offsets
// (the other half by symmetry), the per-offset compaction is a serial scan.
#include "teflow/nn/rulebook.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/geometry/voxel.hpp"

namespace teflow::sparse {
namespace {

// The most cells of a level's grid looked up densely (128 MiB of int32 at most): the `cpu`
// profile's levels (2.6M cells at the finest at batch 2) and the paper grid of one window.
constexpr int64_t kDenseCells = int64_t(1) << 25;

void CheckKernel(const std::vector<int64_t>& shape,
                 const std::vector<int64_t>& kernel,
                 const char* what) {
  if (kernel.size() != shape.size()) {
    throw ShapeError(std::string(what) + ": kernel has " + std::to_string(kernel.size()) +
                     " axes, the grid " + std::to_string(shape.size()));
  }
  for (std::size_t a = 0; a < kernel.size(); ++a) {
    if (kernel[a] < 1)
      throw ShapeError(std::string(what) + ": kernel extent " + std::to_string(kernel[a]) +
                       " must be >= 1");
  }
}

// Row-major key of (b, c_0 .. c_{D-1}) for extents `shape` (non-negative for in-range sites).
struct KeyPacker {
  std::vector<int64_t> shape;
  int64_t Pack(const int32_t* row) const {
    int64_t key = row[0];
    for (std::size_t a = 0; a < shape.size(); ++a) key = key * shape[a] + row[a + 1];
    return key;
  }
};

VoxelIndex IndexRows(const int32_t* c, int64_t n, int64_t cols, const KeyPacker& packer) {
  VoxelIndex index;
  for (int64_t i = 0; i < n; ++i) index.Insert(packer.Pack(c + i * cols), i);
  return index;
}

// Per-offset lists from a table [N, K] of partner rows (−1 = none): the pairs of offset r are
// (table[o][r] as in, o as out) in ascending o.
Rulebook FromTable(const std::vector<int64_t>& table, int64_t n, int64_t k, bool table_is_input) {
  Rulebook rb;
  rb.offset_start.assign(static_cast<std::size_t>(k + 1), 0);
  std::vector<int64_t> count(static_cast<std::size_t>(k), 0);
  for (int64_t o = 0; o < n; ++o)
    for (int64_t r = 0; r < k; ++r) count[r] += table[o * k + r] >= 0;
  for (int64_t r = 0; r < k; ++r) rb.offset_start[r + 1] = rb.offset_start[r] + count[r];
  const int64_t total = rb.offset_start[k];
  rb.in_index = torch::empty({total}, torch::kInt64);
  rb.out_index = torch::empty({total}, torch::kInt64);
  int64_t* in = rb.in_index.data_ptr<int64_t>();
  int64_t* out = rb.out_index.data_ptr<int64_t>();
  std::vector<int64_t> cursor(rb.offset_start.begin(), rb.offset_start.end() - 1);
  for (int64_t o = 0; o < n; ++o) {
    for (int64_t r = 0; r < k; ++r) {
      const int64_t partner = table[o * k + r];
      if (partner < 0) continue;
      const int64_t p = cursor[r]++;
      in[p] = table_is_input ? partner : o;
      out[p] = table_is_input ? o : partner;
    }
  }
  return rb;
}

}  // namespace

Rulebook Rulebook::Transposed() const {
  Rulebook t = *this;
  std::swap(t.in_index, t.out_index);
  std::swap(t.num_in, t.num_out);
  t.fused.reset();
  return t;
}

std::vector<int64_t> StridedShape(const std::vector<int64_t>& shape,
                                  const std::vector<int64_t>& kernel) {
  CheckKernel(shape, kernel, "strided convolution");
  std::vector<int64_t> out(shape.size());
  for (std::size_t a = 0; a < shape.size(); ++a) out[a] = shape[a] / kernel[a];
  return out;
}

Rulebook SubmanifoldRulebook(const torch::Tensor& coords,
                             const std::vector<int64_t>& shape,
                             const std::vector<int64_t>& kernel) {
  CheckKernel(shape, kernel, "submanifold convolution");
  for (int64_t e : kernel) {
    if (e % 2 == 0)
      throw ShapeError("submanifold convolution: kernel extent " + std::to_string(e) +
                       " must be odd");
  }
  const torch::Tensor c = coords.contiguous();
  const int64_t n = c.size(0), cols = c.size(1), d = cols - 1;
  const int32_t* cp = c.data_ptr<int32_t>();
  const KeyPacker packer{shape};
  int64_t k = 1;
  for (int64_t e : kernel) k *= e;
  // Offsets relative to the centre, row-major over the axes; offset k−1−r is −δ_r.
  std::vector<std::vector<int32_t>> delta(static_cast<std::size_t>(k),
                                          std::vector<int32_t>(static_cast<std::size_t>(d)));
  for (int64_t r = 0; r < k; ++r) {
    int64_t rest = r;
    for (int64_t a = d - 1; a >= 0; --a) {
      delta[r][a] = static_cast<int32_t>(rest % kernel[a] - kernel[a] / 2);
      rest /= kernel[a];
    }
  }
  // Sites are found through a dense table of row + 1 per cell (0: empty) where the level's grid
  // (batches × extents) has at most kDenseCells cells, else through the hash.
  int64_t batches = 0;
  for (int64_t i = 0; i < n; ++i) batches = std::max<int64_t>(batches, cp[i * cols] + 1);
  int64_t cells = batches;
  for (int64_t e : shape) cells = cells > kDenseCells ? cells : cells * e;
  const bool dense = n > 0 && cells <= kDenseCells;
  std::vector<int32_t> grid(dense ? static_cast<std::size_t>(cells) : 0, 0);
  VoxelIndex index;
  if (dense) {
    for (int64_t i = 0; i < n; ++i) grid[packer.Pack(cp + i * cols)] = static_cast<int32_t>(i + 1);
  } else {
    index = IndexRows(cp, n, cols, packer);
  }
  const auto find = [&](int64_t key) -> int64_t {
    return dense ? static_cast<int64_t>(grid[key]) - 1 : index.Find(key);
  };
  // Symmetry: the neighbour i of o at offset r < k/2 has o as its neighbour at offset k−1−r, so
  // only the first half of the offsets is searched; each (i, k−1−r) entry has this one writer.
  std::vector<int64_t> table(static_cast<std::size_t>(n * k), -1);
  at::parallel_for(0, n, 2048, [&](int64_t begin, int64_t end) {
    std::vector<int32_t> q(static_cast<std::size_t>(cols));
    for (int64_t o = begin; o < end; ++o) {
      const int32_t* row = cp + o * cols;
      table[o * k + k / 2] = o;
      for (int64_t r = 0; r < k / 2; ++r) {
        q[0] = row[0];
        bool inside = true;
        for (int64_t a = 0; a < d && inside; ++a) {
          q[a + 1] = row[a + 1] + delta[r][a];
          inside = q[a + 1] >= 0 && q[a + 1] < shape[a];
        }
        if (!inside) continue;
        const int64_t i = find(packer.Pack(q.data()));
        if (i < 0) continue;
        table[o * k + r] = i;
        table[i * k + (k - 1 - r)] = o;
      }
    }
  });
  Rulebook rb = FromTable(table, n, k, /*table_is_input=*/true);
  rb.kernel = kernel;
  rb.num_in = rb.num_out = n;
  rb.identity_offset = k / 2;  // the centre: every row is its own neighbour
  rb.mirror_symmetric = true;  // o + δ_r = i  ⇔  i + δ_(K−1−r) = o
  return rb;
}

Rulebook StridedRulebook(const torch::Tensor& coords,
                         const std::vector<int64_t>& shape,
                         const std::vector<int64_t>& kernel,
                         torch::Tensor& coarse_coords) {
  const std::vector<int64_t> coarse_shape = StridedShape(shape, kernel);
  const torch::Tensor c = coords.contiguous();
  const int64_t n = c.size(0), cols = c.size(1), d = cols - 1;
  const int32_t* cp = c.data_ptr<int32_t>();
  const KeyPacker packer{coarse_shape};
  int64_t k = 1;
  for (int64_t e : kernel) k *= e;
  VoxelIndex index;
  std::vector<int32_t> coarse;
  std::vector<int64_t> parent(static_cast<std::size_t>(n), -1),
      offset(static_cast<std::size_t>(n), -1);
  std::vector<int32_t> q(static_cast<std::size_t>(cols));
  int64_t m = 0;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* row = cp + i * cols;
    q[0] = row[0];
    bool inside = true;
    int64_t r = 0;
    for (int64_t a = 0; a < d; ++a) {
      q[a + 1] = static_cast<int32_t>(row[a + 1] / kernel[a]);
      inside = inside && q[a + 1] < coarse_shape[a];
      r = r * kernel[a] + (row[a + 1] - q[a + 1] * kernel[a]);
    }
    if (!inside) continue;  // the dropped last slice of an odd extent
    const int64_t o = index.Insert(packer.Pack(q.data()), m);
    if (o == m) {
      coarse.insert(coarse.end(), q.begin(), q.end());
      ++m;
    }
    parent[i] = o;
    offset[i] = r;
  }
  coarse_coords = torch::from_blob(coarse.data(), {m, cols}, torch::kInt32).clone();
  // Pairs grouped by offset, ascending input row.
  Rulebook rb;
  rb.kernel = kernel;
  rb.num_in = n;
  rb.num_out = m;
  rb.offset_start.assign(static_cast<std::size_t>(k + 1), 0);
  for (int64_t i = 0; i < n; ++i)
    if (offset[i] >= 0) ++rb.offset_start[offset[i] + 1];
  for (int64_t r = 0; r < k; ++r) rb.offset_start[r + 1] += rb.offset_start[r];
  rb.in_index = torch::empty({rb.offset_start[k]}, torch::kInt64);
  rb.out_index = torch::empty({rb.offset_start[k]}, torch::kInt64);
  int64_t* in = rb.in_index.data_ptr<int64_t>();
  int64_t* out = rb.out_index.data_ptr<int64_t>();
  std::vector<int64_t> cursor(rb.offset_start.begin(), rb.offset_start.end() - 1);
  for (int64_t i = 0; i < n; ++i) {
    if (offset[i] < 0) continue;
    const int64_t p = cursor[offset[i]]++;
    in[p] = i;
    out[p] = parent[i];
  }
  return rb;
}

}  // namespace teflow::sparse
