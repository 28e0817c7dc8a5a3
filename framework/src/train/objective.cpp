#include "teflow/train/objective.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

class ComposedSupervisor final : public Supervisor {
 public:
  ComposedSupervisor(std::vector<std::shared_ptr<Supervisor>> parts,
                     std::vector<std::string> names,
                     std::vector<double> weights)
      : parts_(std::move(parts)), names_(std::move(names)), weights_(std::move(weights)) {}

  SupervisorNeeds Needs() const override {
    SupervisorNeeds merged;
    for (const auto& part : parts_) {
      const SupervisorNeeds n = part->Needs();
      merged.frames.insert(merged.frames.end(), n.frames.begin(), n.frames.end());
      merged.dynamic_labels = merged.dynamic_labels || n.dynamic_labels;
      merged.cluster_labels = merged.cluster_labels || n.cluster_labels;
      merged.ground_truth = merged.ground_truth || n.ground_truth;
      if (!n.stored_flow.empty() && !merged.stored_flow.empty() &&
          n.stored_flow != merged.stored_flow) {
        throw ConfigError("supervisor: the composed parts read different stored flows ('" +
                          merged.stored_flow + "' and '" + n.stored_flow +
                          "'); a window carries one (Window::stored_flow)");
      }
      if (!n.stored_flow.empty()) merged.stored_flow = n.stored_flow;
      for (const std::string& name : n.extra_outputs) {
        if (std::find(merged.extra_outputs.begin(), merged.extra_outputs.end(), name) ==
            merged.extra_outputs.end())
          merged.extra_outputs.push_back(name);
      }
    }
    std::sort(merged.frames.begin(), merged.frames.end());
    merged.frames.erase(std::unique(merged.frames.begin(), merged.frames.end()),
                        merged.frames.end());
    return merged;
  }

  std::vector<LossTerm> Compute(const Batch& batch,
                                const std::vector<torch::Tensor>& flow) override {
    return ComputeWithExtras(batch, flow, {});
  }

  std::vector<LossTerm> ComputeWithExtras(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow,
                                          const ExtraOutputs& extras) override {
    std::vector<LossTerm> terms;
    for (std::size_t p = 0; p < parts_.size(); ++p)
      Append(p, parts_[p]->ComputeWithExtras(batch, flow, extras), terms);
    return terms;
  }

  Supervision Inspect(const Batch& batch, const std::vector<torch::Tensor>& flow) override {
    return InspectWithExtras(batch, flow, {});
  }

  Supervision InspectWithExtras(const Batch& batch,
                                const std::vector<torch::Tensor>& flow,
                                const ExtraOutputs& extras) override {
    Supervision out;
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      Supervision part = parts_[p]->InspectWithExtras(batch, flow, extras);
      Append(p, std::move(part.terms), out.terms);
      for (ClusterSupervision& c : part.clusters) out.clusters.push_back(std::move(c));
    }
    return out;
  }

  std::vector<ClusterSupervision> Targets(const Batch& batch,
                                          const std::vector<torch::Tensor>& flow) override {
    std::vector<ClusterSupervision> out;
    for (const auto& part : parts_) {
      for (ClusterSupervision& c : part->Targets(batch, flow)) out.push_back(std::move(c));
    }
    return out;
  }

 private:
  void Append(std::size_t p, std::vector<LossTerm> from, std::vector<LossTerm>& to) const {
    for (LossTerm& t : from) {
      t.name = names_[p] + "." + t.name;
      t.weight *= weights_[p];
      to.push_back(std::move(t));
    }
  }

  std::vector<std::shared_ptr<Supervisor>> parts_;
  std::vector<std::string> names_;
  std::vector<double> weights_;
};

std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::shared_ptr<Supervisor> ComposeSupervisors(std::vector<std::shared_ptr<Supervisor>> parts,
                                               std::vector<std::string> names,
                                               std::vector<double> weights) {
  if (parts.empty() || parts.size() != names.size() || parts.size() != weights.size()) {
    throw ConfigError("composing supervisors: " + std::to_string(parts.size()) + " supervisors, " +
                      std::to_string(names.size()) + " names and " +
                      std::to_string(weights.size()) + " weights");
  }
  return std::make_shared<ComposedSupervisor>(
      std::move(parts), std::move(names), std::move(weights));
}

std::shared_ptr<Supervisor> CreateObjective(const Registry& registry,
                                            const std::vector<ObjectivePart>& parts) {
  if (parts.empty()) throw ConfigError("supervisor: no supervisor named (set supervisor.name)");
  std::vector<std::shared_ptr<Supervisor>> made;
  std::vector<std::string> names;
  std::vector<double> weights;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const ObjectivePart& part = parts[i];
    if (!std::isfinite(part.weight) || part.weight < 0) {
      throw ConfigError(part.where + ": supervisor/" + part.name + ": weight " +
                        Number(part.weight) + "; a weight is finite and >= 0");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (parts[j].name == part.name) {
        throw ConfigError(part.where + ": supervisor/" + part.name +
                          " is already part of the objective (" + parts[j].where +
                          "); one entry per supervisor, its weight scales all of its terms");
      }
    }
    made.push_back(CreateSupervisor(registry, part.name, part.options, part.where));
    names.push_back(part.name);
    weights.push_back(part.weight);
  }
  if (made.size() == 1 && weights.front() == 1.0) return made.front();
  return ComposeSupervisors(std::move(made), std::move(names), std::move(weights));
}

std::vector<std::string> OracleParts(const Registry& registry,
                                     const std::vector<ObjectivePart>& parts) {
  std::vector<std::string> out;
  for (const ObjectivePart& part : parts) {
    if (registry.Has(Supervisor::kKind, part.name) &&
        registry.Find(Supervisor::kKind, part.name).info.oracle) {
      out.push_back("supervisor/" + part.name);
    }
  }
  return out;
}

std::string DescribeObjective(const std::vector<ObjectivePart>& parts) {
  std::string out;
  for (const ObjectivePart& part : parts) {
    if (!out.empty()) out += " + ";
    if (part.weight != 1.0) out += Number(part.weight) + " × ";
    out += part.name;
  }
  return out;
}

}  // namespace teflow
