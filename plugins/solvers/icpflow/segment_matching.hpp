// segment_matching.hpp — ICP-Flow's pairing of the clusters of frame t (src, ego-compensated) with
// those of frame t+1 (dst) and the rigid motion of each matched src cluster (OpenSceneFlow
// src/models/basic/icpflow_lib.py, match_pcds / sanity_check / match_pairs / hist_icp /
// match_eval):
//
//   stage 1  pairs (l, l) for every label l ≥ 0 in either frame (the joint clustering gives a
//            static object one label in both);
//   stage 2  every src label not matched in stage 1 × every dst label not matched in stage 1;
//   each stage: sanity check → register → evaluate → accept → greedy choice;
//   sanity   both sides ≥ min_cluster_size points, xy centroid shift ≤ translation_frame, and per
//            sorted bounding-box extent (smallest, middle, largest) min/max ≥ thres_box;
//   register both segments randomly subsampled to max_points (torch's generator, in pair order);
//            the smaller registered onto the larger (the answer inverted back when swapped):
//            BestTranslation of the histogram peaks and zero, then PointToPointIcp; if its mean
//            nearest-neighbour error is ≥ the initial pose's, the initial pose;
//   evaluate with T·src against dst: errors e_src, e_dst (mean NN distances both ways), inliers
//            (NN < thres_dist), IoU_src = in_src / (|src| + |dst| − in_dst), IoU_dst likewise,
//            translation = centroid(T·src) − centroid(src), roll and pitch (ZYX Euler angles of R);
//   accept   ‖translation‖ ≤ translation_frame, min(IoU) ≥ thres_iou, |roll|, |pitch| ≤
//   thres_rot·90°; choose   per src label, the accepted dst of the lowest min(e_src, e_dst) (ties:
//   the lower dst
//            label), kept when that is < thres_error. Several src clusters may take one dst.
// Points [n, 3] float32, labels [n] int64 (−1 = none); transforms [4, 4] double, src → dst.
#pragma once

#include <torch/types.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace teflow::plugins::icpflow {

struct MatchingParams {
  double thres_dist = 0.1;
  double translation_frame = 1.67;
  double thres_iou = 0.2;
  int64_t max_points = 10000;
  int64_t min_cluster_size = 20;
  double thres_box = 0.1;
  double thres_rot = 0.1;
  double thres_error = 0.2;
  int64_t icp_iterations = 100;
  double relative_rmse = 1e-6;
  int64_t top_k = 5;
  int64_t nms_kernel = 11;
};

struct SegmentRegistration {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  ///< src → dst
  int64_t icp_iterations = 0;
};

/// One pair's registration (the `register` step above, without the subsampling).
SegmentRegistration RegisterSegments(const torch::Tensor& src,
                                     const torch::Tensor& dst,
                                     const MatchingParams& params);

struct PairQuality {
  double src_error = 0.0, dst_error = 0.0;  ///< mean NN distances (m)
  double src_iou = 0.0, dst_iou = 0.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< centroid shift (m)
  double roll_deg = 0.0, pitch_deg = 0.0;
};

/// The `evaluate` step above.
PairQuality EvaluatePair(const torch::Tensor& src,
                         const torch::Tensor& dst,
                         const Eigen::Matrix4d& transform,
                         double thres_dist);

/// The `accept` step above.
bool AcceptPair(const PairQuality& quality, const MatchingParams& params);

struct SegmentMatch {
  int64_t src_label = -1, dst_label = -1;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  PairQuality quality;
  int stage = 1;
};

struct MatchingOutcome {
  std::vector<SegmentMatch>
      matches;  ///< at most one per src label, stage 1 first, labels ascending
  int64_t pairs_registered = 0;
  int64_t icp_iterations = 0;
};

/// Both stages above. `threads` registers pairs in parallel (0 = all cores); the answer does not
/// depend on it.
MatchingOutcome MatchSegments(const torch::Tensor& src_points,
                              const torch::Tensor& dst_points,
                              const torch::Tensor& src_labels,
                              const torch::Tensor& dst_labels,
                              const MatchingParams& params,
                              int threads);

}  // namespace teflow::plugins::icpflow
