#include "teflow/api/solver.hpp"

#include <torch/torch.h>

#include <utility>

namespace teflow {

Solver::~Solver() = default;

SolverNeeds SolverNeeds::Cropped(std::vector<double> range) {
  SolverNeeds needs;
  needs.range = std::move(range);
  return needs;
}

bool SolverPairInputs(const Window& window,
                      const char* owner,
                      torch::Tensor& p0,
                      torch::Tensor& p1,
                      SolverResult& result) {
  const WindowFrame& next = RequireFrame(window, 1, owner);
  p0 = window.points.detach().to(torch::kFloat32).contiguous();
  p1 = next.points.detach().to(torch::kFloat32).contiguous();
  result.flow = torch::zeros({p0.size(0), 3}, torch::kFloat32);
  return p0.size(0) > 0 && p1.size(0) > 0;
}

}  // namespace teflow
