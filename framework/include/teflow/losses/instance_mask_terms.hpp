// teflow/losses/instance_mask_terms.hpp — SemanticFlow's loss terms on a backbone's instance masks
// (YQChen8/SemanticFlow, src/lossfuncs.py; supervisor/semanticflow), per window.
//
// Shapes: p [N, 3] float32 frame t's points (in t+1's coordinates), f [N, 3] float32 residual flow,
// M [N, K] float32 instance masks (rows are probabilities summing to 1; slot 0 = background),
// labels [N] int64 slot labels (0 = background). Every term returns a [] float32 scalar,
// differentiable w.r.t. f and M, and 0 for a window without points.
//   Rigid:       per slot k, the weighted Kabsch fit (R_k, t_k) of p → p + f with weights M[:, k]
//                (detached: no gradient through the fit); blend_i = Σ_k M_ik (R_k p_i + t_k);
//                mean_i ‖blend_i − (p_i + f_i)‖₂.
//   Smoothness:  on at most `max_points` points (evenly spaced rows), w_knn · kNN + w_ball · ball:
//                kNN  = mean_i mean_{j ∈ kNN_k(i)} ‖M_i − M_j‖₁, k = 32 nearest (self included),
//                       a neighbour farther than knn_radius replaced by the nearest (self);
//                ball = mean_i mean_{j ∈ B(i)} ‖M_i − M_j‖₁, B(i) = the first 64 points in index
//                       order within ball_radius (teflow/geometry/ball_query.hpp), padded with the
//                       first found; both summed pair by pair in one fused op (no [N, k, K]
//                       gather), its backward the sign of each difference.
//   Mask focal:  the reference's FocalLoss(α 1, γ 2) given M as its logits (the reference's
//                double softmax, kept): ce_i = −log softmax(M_i)[label_i], p_t = e^(−ce_i),
//                mean_i (1 − p_t)² ce_i.
//   Background:  the reference's BinaryFocalLoss(α 1, γ 2, β 0.5), again over softmax(M):
//                b_i = softmax(M_i)[0], y_i = [label_i ≠ 0], bce_i = −(1 − y_i) log b_i − y_i
//                log(1 − b_i) (logs clamped at −100, as binary_cross_entropy), p_t = e^(−bce_i),
//                mean_i (1 − p_t)² bce_i (its foreground and background halves are equal).
//   Consistency: foreground F = {i : argmax_k M_ik ≠ 0}, at most `max_points` of them (evenly
//                spaced); over the ordered pairs (i, j) of F farther apart than `distance`:
//                mean clamp(cos(M_i, M_j), 0), cos = M_i·M_j / max(‖M_i‖‖M_j‖, 1e−8); the constant
//                `min_loss` when F or the pairs are empty.
#pragma once

#include <torch/types.h>

#include <cstdint>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// [N] int64 slot labels of a window: its cluster id where DynamicClusterMask holds, else 0; ids
/// >= `slots` become 0 (the reference's mapping of labels beyond the head's slots).
TEFLOW_API torch::Tensor InstanceSlotLabels(const Window& window, int64_t slots);

/// The weighted Kabsch fits of p → q, one per column of `weights` [N, K] (>= 0): R [K, 3, 3] and
/// t [K, 3] float64, no gradient, det R = +1 (the reflection corrected). A column summing to 0
/// gives the identity (the reference's fallback for an ill-posed fit).
TEFLOW_API std::pair<torch::Tensor, torch::Tensor> WeightedKabsch(const torch::Tensor& p,
                                                                  const torch::Tensor& q,
                                                                  const torch::Tensor& weights);

TEFLOW_API torch::Tensor RigidMaskTerm(const torch::Tensor& p,
                                       const torch::Tensor& f,
                                       const torch::Tensor& masks);

struct TEFLOW_API MaskSmoothnessOptions {
  int64_t knn = 32;
  double knn_radius = 1.0;
  int64_t ball = 64;
  double ball_radius = 2.0;
  double knn_weight = 3.0;
  double ball_weight = 1.0;
  int64_t max_points = 16384;
};

TEFLOW_API torch::Tensor MaskSmoothnessTerm(const torch::Tensor& p,
                                            const torch::Tensor& masks,
                                            const MaskSmoothnessOptions& options = {});

TEFLOW_API torch::Tensor MaskFocalTerm(const torch::Tensor& masks, const torch::Tensor& labels);

TEFLOW_API torch::Tensor BackgroundFocalTerm(const torch::Tensor& masks,
                                             const torch::Tensor& labels);

TEFLOW_API torch::Tensor ForegroundConsistencyTerm(const torch::Tensor& p,
                                                   const torch::Tensor& masks,
                                                   int64_t max_points = 1024,
                                                   double distance = 6.0,
                                                   double min_loss = 1.0);

/// `count` rows of [0, n) evenly spaced (floor(i·n / count)), all of them when n <= count: the
/// deterministic stand-in for the reference's random subsets.
TEFLOW_API torch::Tensor EvenlySpacedRows(int64_t n, int64_t count);

}  // namespace teflow
