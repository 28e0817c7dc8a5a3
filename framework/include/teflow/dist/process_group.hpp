// teflow/dist/process_group.hpp — the ranks of a data-parallel job joined on LibTorch's c10d:
// a TCP store hosted by rank 0 (or a FileStore), and a Gloo process group over it (Debian's
// LibTorch has no NCCL or MPI group; a CUDA build would add NCCL here).
//
// Every collective may throw DistributedError instead of c10::Error: when a peer is gone (its
// socket closed, or nothing within `timeout`), the message names the rank(s) whose last recorded
// step is behind this rank's (MarkStep), or says that rank 0, which hosts the store, is
// unreachable. Collectives must be called in the same order on every rank (Gloo matches them by
// order).
#pragma once

#include <torch/types.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/dist/launch_environment.hpp"

namespace teflow {

/// How long a rank waits at a barrier for another rank's stage (labelling a dataset, validating,
/// evaluating: hours on a large one). A rank that is gone ends the wait at once (its sockets
/// close); this only bounds a rank that is alive but stuck.
inline constexpr std::chrono::hours kStageWait{24};

class TEFLOW_API ProcessGroup {
 public:
  struct Options {
    std::chrono::milliseconds timeout{
        std::chrono::seconds(60)};  ///< rendezvous and every collective
  };
  /// A collective in flight (AllReduceSumAsync); Wait() throws like the blocking calls.
  class TEFLOW_API Pending {
   public:
    virtual ~Pending();
    virtual void Wait() = 0;
  };

  /// Joins the job `env` describes: rank 0 hosts the TCP store (or all open env.store_file), and
  /// all wait up to the timeout for the others. Throws DistributedError naming the address and
  /// port (or file) and the time waited.
  static std::unique_ptr<ProcessGroup> Join(const DistributedEnvironment& env,
                                            const Options& options);
  virtual ~ProcessGroup();

  virtual int rank() const = 0;
  virtual int world_size() const = 0;

  /// In place on every rank: the root's values.
  virtual void Broadcast(std::vector<torch::Tensor>& tensors, int root = 0) = 0;
  /// In place: the sum over ranks, element by element (one collective for the list).
  virtual void AllReduceSum(std::vector<torch::Tensor>& tensors) = 0;
  virtual std::unique_ptr<Pending> AllReduceSumAsync(torch::Tensor tensor) = 0;
  /// Every rank waits for all; `timeout` 0 = the group's (a rank that is gone ends the wait at
  /// once: its sockets close).
  virtual void Barrier(std::chrono::milliseconds timeout = std::chrono::milliseconds(0)) = 0;

  /// Records in the store that this rank reached `step` (one small write), so that a failure
  /// message can name the ranks that stopped earlier.
  virtual void MarkStep(int64_t step) = 0;
  /// "rank 1 (last step 3)" for each rank whose recorded step is behind the highest one, or a
  /// sentence saying the store is unreachable; "" when every rank is level.
  virtual std::string DescribeLaggingRanks() = 0;
};

}  // namespace teflow
