// teflow/nn/sync_batch_norm.hpp — batch norm whose training statistics are those of every rank's
// sites together (PyTorch's SyncBatchNorm), for data-parallel training (`train.sync_batch_norm`).
//
// With W ranks of batch b, a batch-wide layer (MinkUNet's, Flow4D's 4D network) sees only its
// rank's b windows; synchronised, it normalises with the statistics of all W·b windows, as one
// process of batch W·b does. Per channel c, over the sites x_i of every rank (N in all):
//   forward   μ_c = Σ x / N,  σ²_c = Σ x² / N − μ_c²  (biased; sums in float64, one all-reduce of
//             [2C + 1]: the sums, the sums of squares and the site count),
//             y = (x − μ) / sqrt(σ² + eps) · weight + bias,
//             running_mean ← (1 − m)·running_mean + m·μ, running_var ← (1 − m)·running_var +
//             m·σ²·N/(N − 1);
//   backward  x̂ = (x − μ)/sqrt(σ² + eps), with Σ over every rank (one all-reduce of [2C]):
//             dx = weight/sqrt(σ² + eps) · (dy − Σ dy / N − x̂ · Σ(dy·x̂) / N),
//             dweight = Σ_local dy·x̂, dbias = Σ_local dy  (the gradient averager then averages
//             them over the ranks, as DDP does).
// With each rank's loss the mean over its own windows, the averaged gradients are those of one
// process on the global batch (tests/dist: dist_train_worker --bn --sync-bn).
// Fewer than two sites over all ranks: the running statistics normalise and stay unchanged (the
// ranks agree: the count is reduced). A rank with no site still joins both all-reduces.
//
// Collectives are matched by order, so every rank must run the same synchronised layers in the
// same order in each step and run the backward through them (the trainer backpropagates a zero
// through the prediction on a rank whose loss does not depend on it), and the gradient averager
// must not overlap its buckets with the backward (the trainer turns the overlap off).
#pragma once

#include <torch/nn/modules/batchnorm.h>
#include <torch/types.h>

#include "teflow/core/export.hpp"
#include "teflow/dist/process_group.hpp"

namespace teflow::sparse {

/// While alive, the batch-wide SparseBatchNorm layers that train on this thread synchronise over
/// `group` (nullptr: not synchronised). Scopes nest; the destructor restores the enclosing one.
class TEFLOW_API SyncBatchNormScope {
 public:
  explicit SyncBatchNormScope(ProcessGroup* group);
  ~SyncBatchNormScope();
  SyncBatchNormScope(const SyncBatchNormScope&) = delete;
  SyncBatchNormScope& operator=(const SyncBatchNormScope&) = delete;

 private:
  ProcessGroup* enclosing_;
};

/// The group of the innermost SyncBatchNormScope on this thread, nullptr outside any.
TEFLOW_API ProcessGroup* SyncBatchNormGroup();

/// features [N, C] float32 (N may be 0): the training-mode forward of `bn` with the statistics of
/// every rank of `group`, updating bn's running statistics; differentiable as described above.
TEFLOW_API torch::Tensor SyncBatchNormTrain(const torch::Tensor& features,
                                            torch::nn::BatchNorm1dImpl& bn,
                                            ProcessGroup& group);

}  // namespace teflow::sparse
