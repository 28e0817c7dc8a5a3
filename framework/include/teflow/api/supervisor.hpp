// teflow/api/supervisor.hpp — the Supervisor plugin interface (registry kind "supervisor",
// folder plugins/supervisors/): turns a batch and the backbone's predicted residual flow into
// ordered, named, weighted loss terms. Self-supervised losses (SeFlow, SeFlow++, TeFlow) and
// regularizers are supervisors.
#pragma once

#include <torch/types.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teflow/api/extra_outputs.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/registry.hpp"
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
  /// Window::gt_* are required (supervised losses). Only a plugin registered as an oracle
  /// (TEFLOW_ORACLE_PLUGIN) may ask: CreateSupervisor refuses any other, and reports mark the rows
  /// of oracle plugins.
  bool ground_truth = false;
  /// Name of a per-frame dataset holding a stored flow to learn from (a teacher's absolute flow
  /// t → t+1 for every point, OpenSceneFlow's prediction convention: a scene file's dataset or a
  /// label of the chain, e.g. segmenter/teacher_flow's), copied into Window::stored_flow as
  /// residual flow; empty = none. A non-empty name makes the label stage run (the chain may produce
  /// it).
  std::string stored_flow;
  /// Extra outputs of the backbone the supervisor reads (teflow/api/extra_outputs.hpp), e.g.
  /// {"instance_masks"}: training refuses a backbone that does not name them all in
  /// Backbone::ExtraOutputNames(). Such a supervisor overrides ComputeWithExtras().
  std::vector<std::string> extra_outputs;

  /// `frames` plus dynamic and cluster labels (what the self-supervised losses need).
  static SupervisorNeeds WithLabels(std::vector<int> frames);
};

/// One motion candidate of a cluster's pool, as `teflow supervise` shows it.
struct TEFLOW_API SupervisionCandidate {
  std::array<double, 3> flow{};  ///< per-frame flow vector (m/frame)
  int source = 0;       ///< t' − t of the frame it came from; 0 = the network's own (internal)
  double weight = 1.0;  ///< reliability weight w
  double score = 0.0;   ///< vote S = (M w) of this candidate
  bool agrees_with_winner = false;  ///< M_{a†, this}: averaged into the target
};

/// Why one dynamic cluster got the target it got (supervisors with cluster targets fill this).
struct TEFLOW_API ClusterSupervision {
  std::size_t window = 0;                        ///< index of the window in the batch
  int64_t cluster = 0;                           ///< cluster id (Window::cluster)
  int64_t points = 0;                            ///< |C|
  std::array<double, 3> mean_prediction{};       ///< mean predicted flow of the cluster's points
  std::vector<SupervisionCandidate> candidates;  ///< the pool, in vote order
  int64_t winner = -1;  ///< index into candidates; -1 = no target (the cluster adds no loss)
  std::array<double, 3> target{};  ///< the cluster's supervision target (valid when winner >= 0)
  double mean_error = 0.0;  ///< mean_{i∈C} of the per-point error the loss uses against the target
  std::string note;         ///< e.g. why the cluster has no target
};

/// Terms plus the per-cluster record behind them.
struct TEFLOW_API Supervision {
  std::vector<LossTerm> terms;
  std::vector<ClusterSupervision> clusters;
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

  /// Compute() with the backbone's extra outputs (Needs().extra_outputs names the ones it reads):
  /// what the trainer calls. The default ignores `extras` and returns Compute(); a supervisor that
  /// reads extra outputs overrides this (and may refuse Compute() without them).
  virtual std::vector<LossTerm> ComputeWithExtras(const Batch& batch,
                                                  const std::vector<torch::Tensor>& flow,
                                                  const ExtraOutputs& extras);

  /// Compute() plus, for every dynamic cluster, its candidates, votes, winner and target (for
  /// inspection; slower). The default returns Compute()'s terms and no clusters.
  virtual Supervision Inspect(const Batch& batch, const std::vector<torch::Tensor>& flow);

  /// Inspect() with the backbone's extra outputs (`teflow supervise` with a checkpoint). The
  /// default returns Inspect() for a supervisor that reads no extra outputs, else
  /// ComputeWithExtras()'s terms and no cluster records.
  virtual Supervision InspectWithExtras(const Batch& batch,
                                        const std::vector<torch::Tensor>& flow,
                                        const ExtraOutputs& extras);

  /// Only the per-cluster records (what the targets stage and `teflow targets` measure): a plugin
  /// may skip the terms that do not shape its targets. The default returns Inspect()'s clusters.
  virtual std::vector<ClusterSupervision> Targets(const Batch& batch,
                                                  const std::vector<torch::Tensor>& flow);
};

/// A supervisor whose Compute() and Inspect() share one body: implement Run(), which appends the
/// cluster records to `clusters` when it is not null.
class TEFLOW_API InspectableSupervisor : public Supervisor {
 public:
  std::vector<LossTerm> Compute(const Batch& batch, const std::vector<torch::Tensor>& flow) final;
  Supervision Inspect(const Batch& batch, const std::vector<torch::Tensor>& flow) final;
  std::vector<ClusterSupervision> Targets(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow) final;

 protected:
  virtual std::vector<LossTerm> Run(const Batch& batch,
                                    const std::vector<torch::Tensor>& flow,
                                    std::vector<ClusterSupervision>* clusters) const = 0;
  /// Fills `clusters` for Targets(); the terms it returns are ignored. The default runs Run().
  virtual void RunTargets(const Batch& batch,
                          const std::vector<torch::Tensor>& flow,
                          std::vector<ClusterSupervision>& clusters) const;
};

/// Creates supervisor `name` from `options` and checks its ground-truth access: a supervisor whose
/// Needs() ask for ground truth but which is not registered as an oracle is refused (ConfigError
/// naming it, `context` first). The one way the framework makes supervisors.
TEFLOW_API std::shared_ptr<Supervisor> CreateSupervisor(const Registry& registry,
                                                        const std::string& name,
                                                        const ConfigNode& options,
                                                        const std::string& context = "");

/// Throws ShapeError unless there is one [N_i, 3] flow per window (`plugin` names the caller,
/// e.g. "supervisor/teflow"; the message names the window's scene and frame).
TEFLOW_API void RequireFlowPerWindow(const std::string& plugin,
                                     const Batch& batch,
                                     const std::vector<torch::Tensor>& flow);

/// sum_k weight_k * value_k (a [] float32 tensor; zero for no terms).
TEFLOW_API torch::Tensor TotalLoss(const std::vector<LossTerm>& terms);

}  // namespace teflow
