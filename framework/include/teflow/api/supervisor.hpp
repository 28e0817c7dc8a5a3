// teflow/api/supervisor.hpp — the Supervisor plugin interface (registry kind "supervisor",
// folder plugins/losses/): turns a batch and the backbone's predicted residual flow into ordered,
// named, weighted loss terms. Self-supervised losses (SeFlow, SeFlow++, TeFlow) and regularizers
// are supervisors.
#pragma once

#include <string>
#include <vector>

#include <torch/types.h>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// One term of the objective. The trainer minimises sum_k weight_k * value_k and logs each term.
struct TEFLOW_API LossTerm {
  std::string name;     ///< snake_case, stable (it is a log/CSV column), e.g. "chamfer"
  torch::Tensor value;  ///< [] float32 scalar, differentiable w.r.t. the predicted flow
  double weight = 1.0;  ///< from the plugin's options
};

/// What a supervisor needs from the data pipeline.
struct TEFLOW_API SupervisorNeeds {
  /// Frame offsets relative to t that must be in each window besides t itself (e.g. {+1, -1}).
  std::vector<int> frames;
  bool dynamic_labels = false;  ///< Window::dynamic and WindowFrame::dynamic are required
  bool cluster_labels = false;  ///< Window::cluster is required
};

class TEFLOW_API Supervisor {
 public:
  static constexpr const char* kKind = "supervisor";

  Supervisor() = default;
  virtual ~Supervisor();  // out of line in libteflow_core.so (key function)
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  virtual SupervisorNeeds Needs() const = 0;

  /// `flow[i]`: [N_i, 3] float32 residual flow predicted for `batch.windows[i].points`, on the
  /// batch's device, requiring grad in training. Returns the terms in a fixed order; every value is
  /// a finite scalar for finite input (empty windows contribute zero, never NaN).
  virtual std::vector<LossTerm> Compute(const Batch& batch,
                                        const std::vector<torch::Tensor>& flow) = 0;
};

/// sum_k weight_k * value_k (a [] float32 tensor; zero for no terms).
TEFLOW_API torch::Tensor TotalLoss(const std::vector<LossTerm>& terms);

}  // namespace teflow
