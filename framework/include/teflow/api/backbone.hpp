// teflow/api/backbone.hpp — the Backbone plugin interface (registry kind "backbone"): a trainable
// feed-forward network from a batch of windows to the residual (non-ego) flow of frame t's points.
//
// A backbone is a torch::nn::Module: parameters() for the optimizer, train()/eval(), save/load
// through torch::serialize archives, to(device). Inputs may live on the CPU; the backbone moves
// what it needs to its parameters' device. A backbone may predict more than flow: its extra
// outputs reach the supervisor through ForwardWithExtras() (teflow/api/extra_outputs.hpp).
#pragma once

#include <torch/nn/module.h>
#include <torch/types.h>

#include <string>
#include <vector>

#include "teflow/api/extra_outputs.hpp"
#include "teflow/core/export.hpp"
#include "teflow/data/batch.hpp"

namespace teflow {

/// What a backbone needs in each window.
struct TEFLOW_API BackboneNeeds {
  /// Frame offsets relative to t besides t itself: +1 and the history −1 … −h.
  std::vector<int> frames;
  /// [x_min, y_min, z_min, x_max, y_max, z_max] of the network's grid in frame t+1, metres: the
  /// windows keep only the points inside it (training, validation, evaluation, prediction alike);
  /// empty = every point.
  std::vector<double> range;
  /// A window of `num_frames` frames: t+1 and the past frames t−1 … t−(num_frames − 2), cropped to
  /// `range` (empty: every point).
  static BackboneNeeds ForFrames(int64_t num_frames, std::vector<double> range = {});
};

class TEFLOW_API Backbone : public torch::nn::Module {
 public:
  static constexpr const char* kKind = "backbone";

  Backbone() = default;
  ~Backbone() override;  // out of line in libteflow_core.so (key function)

  virtual BackboneNeeds Needs() const = 0;

  /// Residual flow per window: [N_i, 3] float32 for `batch.windows[i].points`, on the module's
  /// device; points outside the network's grid get 0 (their flow is the pose flow alone).
  /// Throws ShapeError naming the window when a needed frame is missing.
  virtual std::vector<torch::Tensor> Forward(const Batch& batch) = 0;

  /// Names of the extra outputs ForwardWithExtras() fills, e.g. {"instance_masks"}; the default:
  /// none.
  virtual std::vector<std::string> ExtraOutputNames() const;

  /// The flow (as Forward()) and every extra output named by ExtraOutputNames(), from one forward
  /// pass: what the trainer calls. The default: Forward() and no extras. A backbone with extra
  /// outputs overrides this, and its Forward() returns this call's flow.
  virtual BackboneOutputs ForwardWithExtras(const Batch& batch);

  /// The device of the parameters (CPU for a module without any).
  torch::Device ParameterDevice() const;
};

}  // namespace teflow
