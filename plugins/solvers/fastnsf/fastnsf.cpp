// solver/fastnsf — Fast Neural Scene Flow (Li, Zheng, Lucey, Lucey; ICCV 2023), as OpenSceneFlow
// runs it (src/models/fastnsf.py; conf/model/fastnsf.yaml for the defaults):
//
// For each pair, P0 = frame t ego-compensated into t+1 ([N, 3], window.points), P1 = frame t+1:
//   1. the box: lower = floor(min(P0 ∪ P1)·g − 1)/g, upper = ceil(max(P0 ∪ P1)·g + 1)/g per axis,
//      g = grid_factor (cells per metre, 10 = 0.1 m);
//   2. the distance field of P1 on that grid (teflow/geometry/distance_transform.hpp): the EXACT
//      Euclidean distance transform, where the reference uses FastGeodis' one-pass raster
//      approximation (see README);
//   3. one MLP f (teflow/solvers/neural_prior.hpp; Xavier init with init_weight), Adam (lr):
//        L = mean_i D(P0_i + f(P0_i)),  D = trilinear lookup of the field (metres, not squared)
//      every iteration: keep f(P0) of the lowest L so far (≤), early stopping on L (patience,
//      min_delta), backward, step; at most `iterations`.
// The answer is the kept f(P0): [N, 3] float32 residual flow.
#include <torch/torch.h>

#include <cmath>

#include "teflow/api/solver.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/distance_transform.hpp"
#include "teflow/solvers/neural_prior.hpp"

namespace teflow::plugins {

// The shared options (teflow/solvers/neural_prior.hpp; FastNSF's patience is 10) and the grid.
struct FastNsfOptions : NeuralPriorOptions {
  TEFLOW_ARG(double, grid_factor) = 10.0;
  TEFLOW_ARG(bool, init_weight) = true;
  FastNsfOptions() { early_patience_ = 10; }

  template <class V>
  void Visit(V& v) {
    NeuralPriorOptions::Visit(v);
    TEFLOW_FIELD(v, grid_factor, "cells per metre of the distance field (10 = 0.1 m cells)");
    TEFLOW_FIELD(
        v, init_weight, "Xavier-uniform weights and zero biases (the reference's init_weights)");
  }
  void Validate(OptionsCheck& c) const {
    NeuralPriorOptions::Validate(c);
    TEFLOW_REQUIRE(
        c, grid_factor_ > 0 && grid_factor_ <= 100, grid_factor, "0 < grid_factor <= 100");
  }
};

class FastNsf final : public Solver {
 public:
  using Options = FastNsfOptions;
  explicit FastNsf(const Options& options) : options_(options) {}

  SolverNeeds Needs() const override { return SolverNeeds::Cropped(options_.point_cloud_range()); }

  SolverResult Solve(const Window& window, const SolverContext&) override {
    torch::Tensor p0, p1;
    SolverResult result;
    if (!SolverPairInputs(window, "solver/fastnsf", p0, p1, result))
      return result;  // the pose flow alone

    const Options& o = options_;
    const double g = o.grid_factor();
    const torch::Tensor both = torch::cat({p0, p1});
    const torch::Tensor low = std::get<0>(both.min(0)).to(torch::kFloat64),
                        high = std::get<0>(both.max(0)).to(torch::kFloat64);
    std::array<double, 3> lower{}, upper{};
    for (int a = 0; a < 3; ++a) {
      lower[static_cast<std::size_t>(a)] = std::floor(low[a].item<double>() * g - 1.0) / g;
      upper[static_cast<std::size_t>(a)] = std::ceil(high[a].item<double>() * g + 1.0) / g;
    }
    const DistanceGrid field = DistanceGrid::Build(p1, lower, upper, g);

    NeuralPrior net(o.filter_size(), o.layer_size(), o.act_fn());
    if (o.init_weight()) net->XavierInit();
    FitNeuralPrior(
        net->parameters(),
        o,
        [&]() {
          const torch::Tensor flow = net->forward(p0);
          return std::make_pair(flow, field.Lookup(p0 + flow).mean());
        },
        result);
    return result;
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::FastNsf,
              teflow::Solver,
              "fastnsf",
              "Fast Neural Scene Flow: one MLP fitted to a distance transform of the next frame "
              "(test-time optimisation)");
