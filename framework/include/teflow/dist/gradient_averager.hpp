// teflow/dist/gradient_averager.hpp — data-parallel gradients: after every rank's backward, each
// parameter's .grad is the mean over ranks of the ranks' gradients (what PyTorch's DDP computes;
// LibTorch's C++ API has no DDP module, c10d::Reducer is internal).
//
// Parameters are packed into buckets of about `bucket_bytes` (DDP's default 25 MiB), in reverse
// order of registration (a backward produces the last layers' gradients first); one all-reduce per
// bucket on a flat float buffer. With `overlap`, a hook on each parameter copies its gradient into
// its bucket as soon as the backward produces it, and a full bucket's all-reduce starts while the
// backward goes on; buckets start in a fixed order (bucket i only after buckets 0..i−1), the same
// on every rank, as Gloo requires. Without overlap all buckets start after the backward.
// bucket_bytes = 0: one bucket per parameter (no bucketing, for the benchmark).
// A parameter without a gradient in a step (unused) contributes zeros: its .grad becomes the mean
// of the other ranks' gradients (DDP's find_unused_parameters behaviour).
// Usage per step: zero_grad → averager.BeginStep() → loss.backward() → averager.FinishStep() →
// clip → optimizer.step(). Every parameter must be float32 and on the CPU (Gloo's CPU path).
#pragma once

#include <torch/nn/module.h>
#include <torch/types.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/dist/process_group.hpp"

namespace teflow {

class TEFLOW_API GradientAverager {
 public:
  static constexpr int64_t kDefaultBucketBytes = 25 * 1024 * 1024;

  GradientAverager(std::vector<torch::Tensor> parameters,
                   ProcessGroup& group,
                   int64_t bucket_bytes = kDefaultBucketBytes,
                   bool overlap = true);
  ~GradientAverager();
  GradientAverager(const GradientAverager&) = delete;
  GradientAverager& operator=(const GradientAverager&) = delete;

  /// Before the backward: clears the buckets and arms the hooks.
  void BeginStep();
  /// After the backward: starts the buckets not yet started, waits for all, and writes each
  /// parameter's averaged gradient into its .grad. Throws DistributedError when a rank is gone.
  void FinishStep();

  int64_t buckets() const;
  /// The parameters (indices into the constructor's list) of bucket `b`, in bucket order.
  const std::vector<int64_t>& BucketParameters(int64_t b) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Every rank gets rank 0's values of `tensors` (a module's parameters and buffers), in place;
/// one broadcast per dtype.
TEFLOW_API void BroadcastFromRankZero(const std::vector<torch::Tensor>& tensors,
                                      ProcessGroup& group);
/// The same for a module's parameters and buffers (its batch-norm statistics): every rank then
/// holds rank 0's model.
TEFLOW_API void BroadcastFromRankZero(const torch::nn::Module& module, ProcessGroup& group);

}  // namespace teflow
