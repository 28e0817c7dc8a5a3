// teflow/eval/evaluate_backbone.hpp — a trained backbone over the evaluation frames of a set of
// scenes: for every t in TargetFrames(size, history) with ground truth, the window's residual
// flow (eval mode, no gradients) plus the pose flow is the prediction for frame t's kept points;
// every other point (ground, outside the range) gets the pose flow alone, as in OpenSceneFlow.
// The metrics are those of teflow/eval/evaluator.hpp.
#pragma once

#include <string>
#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/eval/evaluator.hpp"

namespace teflow {

TEFLOW_API EvalReport EvaluateBackbone(Backbone& backbone, const std::vector<const Scene*>& scenes,
                                       const WindowOptions& window, const std::vector<MetricRequest>& metrics,
                                       const std::string& label);

}  // namespace teflow
