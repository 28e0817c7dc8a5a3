// teflow/losses/seflow_terms.hpp — the per-window pieces of OpenSceneFlow's seflowLoss that SeFlow
// and SeFlow++ share (reference/networks-losses-training.md §4.3–4.4): the static term, the
// qualification of a window for the dynamic terms, and the moved-cluster ("cluster_based_pc0pc1")
// term against frame t+1.
//
// Shapes: p [N, 3] frame t's points (t+1 coordinates), f [N, 3] residual flow (float32 or float64,
// differentiable), dyn [N] bool (teflow/losses/window_labels.hpp), next frame t+1.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"
#include "teflow/data/batch.hpp"
#include "teflow/losses/term_weights.hpp"

namespace teflow {

/// The options of supervisor/seflow and supervisor/seflowpp.
struct SeflowOptions {
  TEFLOW_ARG(double, truncate) = 4.0;
  TEFLOW_ARG(int64_t, min_dynamic_points) = 256;
  TEFLOW_ARG(SelfSupervisedWeights, weights) = {};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, truncate, "chamfer truncation (squared metres)");
    TEFLOW_FIELD(
        v,
        min_dynamic_points,
        "dynamic terms: dynamic points needed in frame t and in the frame it is matched to");
    TEFLOW_FIELD(v, weights, "term weights");
  }
  void Validate(OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, truncate_ > 0, truncate, "truncate > 0");
    TEFLOW_REQUIRE(c, min_dynamic_points_ >= 0, min_dynamic_points, ">= 0");
    weights_.Validate(c);
  }
};

/// mean_{i static} ‖f_i‖₂, or 0 when every point is dynamic.
TEFLOW_API torch::Tensor StaticFlowTerm(const torch::Tensor& f, const torch::Tensor& dyn);

/// More than `min_points` dynamic points in frame t (`dyn`) and in the frame it is matched to
/// (`dyn_target`).
TEFLOW_API bool QualifiesForDynamicTerms(const torch::Tensor& dyn,
                                         const torch::Tensor& dyn_target,
                                         int64_t min_points);

/// The moved-cluster term summed over a batch: Add() each qualifying window, then Loss().
///   For every cluster C of a window: m_C = the moved-cluster target (teflow/losses/
///   moved_cluster_target.hpp) from the 1-NN of p (without flow) in frame t+1; every point adds
///   ‖f_i − m_C‖₂; Loss = the mean over all such points of the batch. No cluster with a target but
///   a qualifying window: the mean of the NN distances d ≤ τ there (a constant, the reference's
///   fallback); no qualifying window: 0.
/// With `inspect`, every cluster's record (one candidate: the chosen NN displacement) is appended.
class TEFLOW_API MovedClusterTerm {
 public:
  explicit MovedClusterTerm(double truncate, std::vector<ClusterSupervision>* inspect = nullptr)
      : truncate_(truncate), inspect_(inspect) {}
  void Add(std::size_t window_index,
           const Window& window,
           const WindowFrame& next,
           const torch::Tensor& p,
           const torch::Tensor& f,
           const torch::Tensor& dyn);
  torch::Tensor Loss(const torch::TensorOptions& options) const;
  int64_t qualifying() const { return qualifying_; }

 private:
  double truncate_;
  std::vector<ClusterSupervision>* inspect_;
  int64_t qualifying_ = 0;
  std::vector<torch::Tensor> errors_, fallback_;
};

/// The frame of `window` at `offset`, or nullptr.
TEFLOW_API const WindowFrame* FrameAt(const Window& window, int offset);

/// SeFlow's terms of one window against its frame t+1 (τ = `truncate`), as supervisor/seflow and
/// supervisor/semanticflow each add them up over a batch: chamfer = CD_τ(p + f, q) (0 with no
/// points on a side or no pair within τ), static_flow = StaticFlowTerm, and, when the window
/// qualifies (QualifiesForDynamicTerms with the labels of teflow/losses/window_labels.hpp),
/// dynamic_chamfer = CD_τ(p[dyn] + f[dyn], q[dyn]) and the window's clusters added to `moved`
/// (otherwise dynamic_chamfer is 0 and `moved` unchanged). p = the window's points in f's dtype.
/// Throws ShapeError naming `owner` and the window when it has no frame t+1.
struct SeflowWindowTerms {
  torch::Tensor chamfer, static_flow, dynamic_chamfer;
  bool qualifies = false;
};
TEFLOW_API SeflowWindowTerms SeflowTermsOfWindow(const char* owner,
                                                 std::size_t window_index,
                                                 const Window& window,
                                                 const torch::Tensor& f,
                                                 double truncate,
                                                 int64_t min_dynamic_points,
                                                 MovedClusterTerm& moved);

}  // namespace teflow
