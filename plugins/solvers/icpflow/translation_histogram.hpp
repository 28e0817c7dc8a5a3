// translation_histogram.hpp — ICP-Flow's initial translation of one segment pair (Lin & Caesar,
// CVPR 2024; OpenSceneFlow src/models/basic/icpflow_lib.py, estimate_init_pose_batch and its CUDA
// histlib), re-implemented on the CPU:
//
//   bins   x, y: the reference's arange(−r, r + c − 1e-8, c) (r = translation_frame 1.67 m,
//          c = thres_dist 0.1 m: 35 values −1.67 … 1.73); z: arange(−c, 2c − 1e-8, c) (−0.1, 0,
//          0.1);
//   H      a 3-D histogram of every pairwise difference dst_j − src_i inside [bins.front,
//   bins.back)
//          per axis, with len(bins) cells per axis (so a cell is (back − front) / len wide: 0.0971
//          m in x, y and 0.0667 m in z, not c — the reference's layout, kept);
//   peaks  the cells equal to the maximum of their kernel³ neighbourhood (3-D max pooling, stride
//   1,
//          kernel 11), the top_k (5) by count (ties: the lower flat index), each placed at the
//          bins' value of its index (the reference adds thres_dist // 2, which is 0.0 in Python);
//   pick   among the peaks and the zero translation, the one with the lowest
//          min(mean_i ‖src_i + t − NN_dst‖, mean_j ‖dst_j − NN_{src+t}‖) (ties: the first).
// Points are [n, 3] float32 CPU tensors; counts are float32 [len_x, len_y, len_z].
#pragma once

#include <torch/types.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace teflow {
class KdTree;
}

namespace teflow::plugins::icpflow {

struct TranslationBins {
  std::vector<float> x, y, z;  ///< the reference's bin values per axis (ascending)
};

/// The reference's bins for a translation range ±range_xy (m) in x and y and a cell of `cell` (m).
TranslationBins ReferenceBins(double range_xy, double cell);

/// Counts of dst_j − src_i per cell (above): [len_x, len_y, len_z] float32.
torch::Tensor TranslationHistogram(const torch::Tensor& src,
                                   const torch::Tensor& dst,
                                   const TranslationBins& bins);

/// The top_k non-maximum-suppressed peaks of `histogram` (above), as translations (m), strongest
/// first.
std::vector<Eigen::Vector3d> HistogramPeaks(const torch::Tensor& histogram,
                                            const TranslationBins& bins,
                                            int64_t top_k,
                                            int64_t kernel);

/// Mean Euclidean distance from each query to its nearest point in `tree` (0 for no query).
double MeanNearestDistance(const torch::Tensor& queries, const KdTree& tree);

/// The candidate (peaks, then zero) with the lowest two-sided mean nearest-neighbour distance
/// (above). `src_tree` and `dst_tree` index `src` and `dst`.
Eigen::Vector3d BestTranslation(const torch::Tensor& src,
                                const torch::Tensor& dst,
                                const KdTree& src_tree,
                                const KdTree& dst_tree,
                                std::vector<Eigen::Vector3d> candidates);

}  // namespace teflow::plugins::icpflow
