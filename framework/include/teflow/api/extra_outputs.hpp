// teflow/api/extra_outputs.hpp — what a backbone predicts beside the flow, and how it reaches the
// supervisor: the extra-outputs channel of the plugin interfaces.
//
// A backbone that predicts more than flow (SemanticFlow's instance masks, a confidence, a
// segmentation) names its extra outputs in Backbone::ExtraOutputNames() and fills them in
// Backbone::ForwardWithExtras(). A supervisor that reads them lists the names it needs in
// SupervisorNeeds::extra_outputs and overrides Supervisor::ComputeWithExtras(). The trainer calls
// ForwardWithExtras() and ComputeWithExtras() on every step; before the first, RequireExtraOutputs
// (teflow/api/window_needs.hpp) refuses a supervisor whose names the backbone does not produce.
// Evaluation, prediction and distillation read the flow alone (Backbone::Forward()).
#pragma once

#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// Extra outputs by name: one tensor per window of the batch, [N_i, ...] (first dimension = the
/// window's points, in the order of `batch.windows[i].points`), any dtype, on the module's device,
/// differentiable in training like the flow.
using ExtraOutputs = std::map<std::string, std::vector<torch::Tensor>>;

/// Everything a backbone predicts for a batch.
struct TEFLOW_API BackboneOutputs {
  std::vector<torch::Tensor> flow;  ///< [N_i, 3] float32 residual flow per window (Forward())
  ExtraOutputs extras;              ///< the extra outputs named by ExtraOutputNames()
};

/// The extra output `name` of `extras`, checked: present and one [N_i, ...] tensor per window.
/// Throws ShapeError naming `plugin` (the reader, e.g. "supervisor/semanticflow"), the output and
/// the window otherwise.
TEFLOW_API const std::vector<torch::Tensor>& ExtraOutput(const ExtraOutputs& extras,
                                                         const std::string& name,
                                                         const Batch& batch,
                                                         const std::string& plugin);

}  // namespace teflow
