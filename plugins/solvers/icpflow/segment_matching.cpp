// segment_matching.cpp — see segment_matching.hpp.
#include "segment_matching.hpp"

#include <torch/torch.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include "point_to_point_icp.hpp"
#include "teflow/core/parallel.hpp"
#include "teflow/geometry/knn.hpp"
#include "translation_histogram.hpp"

namespace teflow::plugins::icpflow {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

using LabelRows = std::map<int64_t, std::vector<int64_t>>;

LabelRows RowsByLabel(const torch::Tensor& labels) {
  LabelRows rows;
  const auto l = labels.accessor<int64_t, 1>();
  for (int64_t i = 0; i < labels.size(0); ++i)
    if (l[i] >= 0) rows[l[i]].push_back(i);
  return rows;
}

struct SegmentStats {
  int64_t count = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::array<double, 3> extents{};  ///< bounding-box sides, ascending
};

SegmentStats Stats(const torch::Tensor& points, const std::vector<int64_t>& rows) {
  const auto p = points.accessor<float, 2>();
  SegmentStats s;
  s.count = static_cast<int64_t>(rows.size());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int64_t r : rows) {
    const Eigen::Vector3d q(p[r][0], p[r][1], p[r][2]);
    s.mean += q;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if (s.count > 0) s.mean /= static_cast<double>(s.count);
  for (int a = 0; a < 3; ++a)
    s.extents[static_cast<std::size_t>(a)] = s.count > 0 ? std::abs(hi[a] - lo[a]) : 0.0;
  std::sort(s.extents.begin(), s.extents.end());
  return s;
}

bool Sane(const SegmentStats& a, const SegmentStats& b, const MatchingParams& params) {
  if (std::min(a.count, b.count) < params.min_cluster_size) return false;
  if ((b.mean - a.mean).head<2>().norm() > params.translation_frame) return false;
  for (std::size_t k = 0; k < 3; ++k) {
    if (std::min(a.extents[k], b.extents[k]) <
        params.thres_box * std::max(a.extents[k], b.extents[k]))
      return false;
  }
  return true;
}

// The segment's points, randomly subsampled to max_points when larger (torch's generator).
torch::Tensor SegmentPoints(const torch::Tensor& points,
                            const std::vector<int64_t>& rows,
                            int64_t max_points) {
  torch::Tensor index = torch::tensor(rows, torch::kInt64);
  if (index.size(0) > max_points)
    index = index.index_select(0, torch::randperm(index.size(0)).slice(0, 0, max_points));
  return points.index_select(0, index).contiguous();
}

struct Candidate {
  int64_t src_label = -1, dst_label = -1;
  torch::Tensor src, dst;
  SegmentRegistration registration;
  PairQuality quality;
  bool accepted = false;
};

std::vector<SegmentMatch> RunStage(const std::vector<std::pair<int64_t, int64_t>>& pairs,
                                   const torch::Tensor& src_points,
                                   const torch::Tensor& dst_points,
                                   const LabelRows& src_rows,
                                   const LabelRows& dst_rows,
                                   const MatchingParams& params,
                                   int threads,
                                   int stage,
                                   MatchingOutcome& outcome) {
  std::vector<Candidate> candidates;
  for (const auto& [s, d] : pairs) {  // subsampled in pair order, before any thread starts
    Candidate c;
    c.src_label = s, c.dst_label = d;
    c.src = SegmentPoints(src_points, src_rows.at(s), params.max_points);
    c.dst = SegmentPoints(dst_points, dst_rows.at(d), params.max_points);
    candidates.push_back(std::move(c));
  }
  ParallelBlocks(static_cast<int64_t>(candidates.size()),
                 WorkerCount(threads),
                 1,
                 [&](int, int64_t begin, int64_t end) {
                   for (int64_t k = begin; k < end; ++k) {
                     Candidate& c = candidates[static_cast<std::size_t>(k)];
                     c.registration = RegisterSegments(c.src, c.dst, params);
                     c.quality =
                         EvaluatePair(c.src, c.dst, c.registration.transform, params.thres_dist);
                     c.accepted = AcceptPair(c.quality, params);
                   }
                 });
  std::map<int64_t, const Candidate*> best;  // per src label, pairs in ascending (src, dst) order
  for (const Candidate& c : candidates) {
    outcome.pairs_registered += 1;
    outcome.icp_iterations += c.registration.icp_iterations;
    if (!c.accepted) continue;
    const double error = std::min(c.quality.src_error, c.quality.dst_error);
    auto it = best.find(c.src_label);
    if (it == best.end() ||
        error < std::min(it->second->quality.src_error, it->second->quality.dst_error))
      best[c.src_label] = &c;
  }
  std::vector<SegmentMatch> matches;
  for (const auto& [label, c] : best) {
    if (!(std::min(c->quality.src_error, c->quality.dst_error) < params.thres_error)) continue;
    SegmentMatch m;
    m.src_label = label, m.dst_label = c->dst_label;
    m.transform = c->registration.transform;
    m.quality = c->quality;
    m.stage = stage;
    matches.push_back(m);
  }
  return matches;
}

}  // namespace

SegmentRegistration RegisterSegments(const torch::Tensor& src,
                                     const torch::Tensor& dst,
                                     const MatchingParams& params) {
  SegmentRegistration out;
  if (src.size(0) == 0 || dst.size(0) == 0) return out;
  const bool swapped = src.size(0) > dst.size(0);  // the smaller onto the larger
  const torch::Tensor& a = swapped ? dst : src;
  const torch::Tensor& b = swapped ? src : dst;
  const KdTree tree_a(a, KnnBackend::kCompact, 0, 1);
  const KdTree tree_b(b, KnnBackend::kCompact, 0, 1);
  const TranslationBins bins = ReferenceBins(params.translation_frame, params.thres_dist);
  const std::vector<Eigen::Vector3d> peaks =
      HistogramPeaks(TranslationHistogram(a, b, bins), bins, params.top_k, params.nms_kernel);
  Eigen::Matrix4d init = Eigen::Matrix4d::Identity();
  init.topRightCorner<3, 1>() = BestTranslation(a, b, tree_a, tree_b, peaks);
  const IcpOutcome icp = PointToPointIcp(
      a, b, tree_b, init, params.thres_dist, params.icp_iterations, params.relative_rmse);
  out.icp_iterations = icp.iterations;
  const double error_init = MeanNearestDistance(Transformed(a, init), tree_b);
  const double error_icp = MeanNearestDistance(Transformed(a, icp.transform), tree_b);
  out.transform = error_icp >= error_init ? init : icp.transform;
  if (swapped) out.transform = Eigen::Isometry3d(out.transform).inverse(Eigen::Isometry).matrix();
  return out;
}

PairQuality EvaluatePair(const torch::Tensor& src,
                         const torch::Tensor& dst,
                         const Eigen::Matrix4d& transform,
                         double thres_dist) {
  PairQuality q;
  if (src.size(0) == 0 || dst.size(0) == 0) return q;
  const torch::Tensor moved = Transformed(src, transform);
  const KdTree dst_tree(dst, KnnBackend::kCompact, 0, 1);
  const KdTree moved_tree(moved, KnnBackend::kCompact, 0, 1);
  const torch::Tensor src_distance = dst_tree.Query(moved, 1, 1).dist2.select(1, 0).sqrt();
  const torch::Tensor dst_distance = moved_tree.Query(dst, 1, 1).dist2.select(1, 0).sqrt();
  const auto n_src = static_cast<double>(src.size(0)), n_dst = static_cast<double>(dst.size(0));
  const double in_src = src_distance.lt(thres_dist).sum().item<double>();
  const double in_dst = dst_distance.lt(thres_dist).sum().item<double>();
  q.src_error = src_distance.mean().item<double>();
  q.dst_error = dst_distance.mean().item<double>();
  q.src_iou = in_src / (n_src + n_dst - in_dst);
  q.dst_iou = in_dst / (n_src + n_dst - in_src);
  const torch::Tensor shift = (moved - src).to(torch::kFloat64).mean(0);
  q.translation =
      Eigen::Vector3d(shift[0].item<double>(), shift[1].item<double>(), shift[2].item<double>());
  // ZYX Euler angles R = Rz(yaw) Ry(pitch) Rx(roll): pitch = asin(−R20), roll = atan2(R21, R22).
  const Eigen::Matrix3d r = transform.topLeftCorner<3, 3>();
  q.pitch_deg = std::asin(std::clamp(-r(2, 0), -1.0, 1.0)) * kRadToDeg;
  q.roll_deg = std::atan2(r(2, 1), r(2, 2)) * kRadToDeg;
  return q;
}

bool AcceptPair(const PairQuality& quality, const MatchingParams& params) {
  if (quality.translation.norm() > params.translation_frame) return false;
  if (std::min(quality.src_iou, quality.dst_iou) < params.thres_iou) return false;
  const double max_rotation = params.thres_rot * 90.0;
  return std::max(std::abs(quality.roll_deg), std::abs(quality.pitch_deg)) <= max_rotation;
}

MatchingOutcome MatchSegments(const torch::Tensor& src_points,
                              const torch::Tensor& dst_points,
                              const torch::Tensor& src_labels,
                              const torch::Tensor& dst_labels,
                              const MatchingParams& params,
                              int threads) {
  MatchingOutcome outcome;
  const LabelRows src_rows = RowsByLabel(src_labels), dst_rows = RowsByLabel(dst_labels);
  std::map<int64_t, SegmentStats> src_stats, dst_stats;
  for (const auto& [l, rows] : src_rows) src_stats[l] = Stats(src_points, rows);
  for (const auto& [l, rows] : dst_rows) dst_stats[l] = Stats(dst_points, rows);
  auto sane_pairs = [&](const std::set<int64_t>& src_set,
                        const std::set<int64_t>& dst_set,
                        bool same_label_only) {
    std::vector<std::pair<int64_t, int64_t>> pairs;
    for (int64_t s : src_set) {
      for (int64_t d : dst_set) {
        if (same_label_only && s != d) continue;
        if (Sane(src_stats.at(s), dst_stats.at(d), params)) pairs.emplace_back(s, d);
      }
    }
    return pairs;
  };
  std::set<int64_t> src_set, dst_set;
  for (const auto& [l, rows] : src_rows) src_set.insert(l);
  for (const auto& [l, rows] : dst_rows) dst_set.insert(l);

  // Stage 1: the same label on both sides.
  outcome.matches = RunStage(sane_pairs(src_set, dst_set, true),
                             src_points,
                             dst_points,
                             src_rows,
                             dst_rows,
                             params,
                             threads,
                             1,
                             outcome);
  // Stage 2: what stage 1 left, every src label with every dst label (nothing when stage 1 matched
  // every label: the reference's skip of this stage).
  for (const SegmentMatch& m : outcome.matches) {
    src_set.erase(m.src_label);
    dst_set.erase(m.dst_label);
  }
  const std::vector<SegmentMatch> dynamic = RunStage(sane_pairs(src_set, dst_set, false),
                                                     src_points,
                                                     dst_points,
                                                     src_rows,
                                                     dst_rows,
                                                     params,
                                                     threads,
                                                     2,
                                                     outcome);
  outcome.matches.insert(outcome.matches.end(), dynamic.begin(), dynamic.end());
  return outcome;
}

}  // namespace teflow::plugins::icpflow
