#include "teflow/api/supervisor.hpp"

#include <torch/torch.h>

#include <utility>

#include "teflow/core/error.hpp"

namespace teflow {

Supervisor::~Supervisor() = default;

Supervision Supervisor::Inspect(const Batch& batch, const std::vector<torch::Tensor>& flow) {
  Supervision out;
  out.terms = Compute(batch, flow);
  return out;
}

std::vector<LossTerm> Supervisor::ComputeWithExtras(const Batch& batch,
                                                    const std::vector<torch::Tensor>& flow,
                                                    const ExtraOutputs& /*extras*/) {
  return Compute(batch, flow);
}

Supervision Supervisor::InspectWithExtras(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow,
                                          const ExtraOutputs& extras) {
  if (Needs().extra_outputs.empty()) return Inspect(batch, flow);
  Supervision out;  // a reader of extras that does not inspect: its terms, no cluster records
  out.terms = ComputeWithExtras(batch, flow, extras);
  return out;
}

std::vector<ClusterSupervision> Supervisor::Targets(const Batch& batch,
                                                    const std::vector<torch::Tensor>& flow) {
  return Inspect(batch, flow).clusters;
}

SupervisorNeeds SupervisorNeeds::WithLabels(std::vector<int> frames) {
  SupervisorNeeds needs;
  needs.frames = std::move(frames);
  needs.dynamic_labels = true;
  needs.cluster_labels = true;
  return needs;
}

std::vector<LossTerm> InspectableSupervisor::Compute(const Batch& batch,
                                                     const std::vector<torch::Tensor>& flow) {
  return Run(batch, flow, nullptr);
}

Supervision InspectableSupervisor::Inspect(const Batch& batch,
                                           const std::vector<torch::Tensor>& flow) {
  Supervision out;
  out.terms = Run(batch, flow, &out.clusters);
  return out;
}

std::shared_ptr<Supervisor> CreateSupervisor(const Registry& registry,
                                             const std::string& name,
                                             const ConfigNode& options,
                                             const std::string& context) {
  const PluginEntry& entry = registry.Find(Supervisor::kKind, name, context);
  auto supervisor = registry.Create<Supervisor>(name, options, context);
  if (supervisor->Needs().ground_truth && !entry.info.oracle) {
    throw ConfigError(
        (context.empty() ? std::string() : context + ": ") + "supervisor/" + name +
        " asks for the ground truth (SupervisorNeeds::ground_truth) but is not registered as an "
        "oracle "
        "(library " +
        (entry.info.library.empty() ? std::string("in-process") : entry.info.library) +
        "); a self-supervised loss must never see the ground truth. A supervised loss registers "
        "with "
        "TEFLOW_ORACLE_PLUGIN, which marks every report row that uses it");
  }
  return supervisor;
}

std::vector<ClusterSupervision> InspectableSupervisor::Targets(
    const Batch& batch, const std::vector<torch::Tensor>& flow) {
  std::vector<ClusterSupervision> clusters;
  RunTargets(batch, flow, clusters);
  return clusters;
}

void InspectableSupervisor::RunTargets(const Batch& batch,
                                       const std::vector<torch::Tensor>& flow,
                                       std::vector<ClusterSupervision>& clusters) const {
  Run(batch, flow, &clusters);
}

void RequireFlowPerWindow(const std::string& plugin,
                          const Batch& batch,
                          const std::vector<torch::Tensor>& flow) {
  if (flow.size() != batch.size()) {
    throw ShapeError(plugin + ": " + std::to_string(flow.size()) + " flows for " +
                     std::to_string(batch.size()) + " windows");
  }
  for (std::size_t s = 0; s < batch.size(); ++s) {
    const Window& win = batch.windows[s];
    const torch::Tensor& f = flow[s];
    const int64_t n = win.points.defined() ? win.points.size(0) : 0;
    if (!f.defined() || f.dim() != 2 || f.size(0) != n || f.size(1) != 3) {
      throw ShapeError(plugin + ": window " + std::to_string(s) + " (" + win.scene + ", frame " +
                       std::to_string(win.frame_index) + "): flow " +
                       (f.defined() ? c10::str(f.sizes()) : std::string("undefined")) + " for " +
                       std::to_string(n) + " points; expected [" + std::to_string(n) + ", 3]");
    }
  }
}

torch::Tensor TotalLoss(const std::vector<LossTerm>& terms) {
  torch::Tensor total = torch::zeros({});
  for (const LossTerm& term : terms) {
    if (!term.value.defined()) continue;
    total = total.to(term.value.device()) + term.weight * term.value;
  }
  return total;
}

}  // namespace teflow
