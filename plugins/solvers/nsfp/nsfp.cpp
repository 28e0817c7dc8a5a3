// solver/nsfp — Neural Scene Flow Prior (Li, Kaesemodel Pontes & Lucey, NeurIPS 2021), as
// OpenSceneFlow runs it (src/models/nsfp.py; conf/model/nsfp.yaml for the defaults):
//
// For each pair, a fresh forward MLP f and a backward MLP g (an exact copy of f at the start,
// teflow/solvers/neural_prior.hpp) are fitted with Adam (lr, no weight decay) on
//   P0 = frame t ego-compensated into t+1 ([N, 3], window.points), P1 = frame t+1 ([M, 3]):
//     W = P0 + f(P0),  B = W − g(W)
//     L = T(W, P1) + T(B, P0),   T(A, C) = mean_i τ(d(a_i, C)) + mean_j τ(d(c_j, A)),
//     d = squared distance to the nearest point, τ(d) = d for d < truncate (2 m²), else 0
//   (the truncated chamfer of OpenSceneFlow's CUDA chamfer: far pairs count 0 in the mean, and
//   pass no gradient). Every iteration: evaluate L; keep f(P0) of the lowest L so far (≤);
//   early stopping (patience, min_delta) on L; then backward and step. At most `iterations`.
// The answer is the kept f(P0): [N, 3] float32 residual flow. Nearest neighbours: exact k-d
// trees (P0 and P1 once, W and B every iteration), no gradient through the search.
#include <torch/torch.h>

#include "teflow/api/solver.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/knn.hpp"
#include "teflow/solvers/neural_prior.hpp"

namespace teflow::plugins {

// The shared options (teflow/solvers/neural_prior.hpp) and NSFP's truncation.
struct NsfpOptions : NeuralPriorOptions {
  TEFLOW_ARG(double, truncate) = 2.0;

  template <class V>
  void Visit(V& v) {
    NeuralPriorOptions::Visit(v);
    TEFLOW_FIELD(v, truncate, "squared nearest-neighbour distances at or above this count 0 (m^2)");
  }
  void Validate(OptionsCheck& c) const {
    NeuralPriorOptions::Validate(c);
    TEFLOW_REQUIRE(c, truncate_ > 0, truncate, "truncate > 0");
  }
};

// mean_i τ(‖a_i − b_nn(i)‖²) with the nearest neighbours from `tree` (built over b).
torch::Tensor TruncatedTerm(const torch::Tensor& a,
                            const torch::Tensor& b,
                            const KdTree& tree,
                            double truncate,
                            int threads) {
  const torch::Tensor nearest = tree.Query(a.detach(), 1, threads).index.select(1, 0);
  const torch::Tensor d = (a - b.index_select(0, nearest)).pow(2).sum(1);
  return torch::where(d < truncate, d, torch::zeros_like(d)).mean();
}

class Nsfp final : public Solver {
 public:
  using Options = NsfpOptions;
  explicit Nsfp(const Options& options) : options_(options) {}

  SolverNeeds Needs() const override { return SolverNeeds::Cropped(options_.point_cloud_range()); }

  SolverResult Solve(const Window& window, const SolverContext& context) override {
    torch::Tensor p0, p1;
    SolverResult result;
    if (!SolverPairInputs(window, "solver/nsfp", p0, p1, result))
      return result;  // the pose flow alone

    const Options& o = options_;
    NeuralPrior forward(o.filter_size(), o.layer_size(), o.act_fn());
    NeuralPrior backward = CloneNeuralPrior(forward, o.filter_size(), o.layer_size(), o.act_fn());
    std::vector<torch::Tensor> parameters = forward->parameters();
    for (const torch::Tensor& p : backward->parameters()) parameters.push_back(p);
    const KdTree tree0(p0, KnnBackend::kCompact, 0, context.threads);
    const KdTree tree1(p1, KnnBackend::kCompact, 0, context.threads);
    const int threads = context.threads;
    const double truncate = o.truncate();
    FitNeuralPrior(
        parameters,
        o,
        [&]() {
          const torch::Tensor flow = forward->forward(p0);
          const torch::Tensor warped = p0 + flow;
          const torch::Tensor back = warped - backward->forward(warped);
          const KdTree tree_warped(warped.detach(), KnnBackend::kCompact, 0, threads);
          const KdTree tree_back(back.detach(), KnnBackend::kCompact, 0, threads);
          const torch::Tensor loss = TruncatedTerm(warped, p1, tree1, truncate, threads) +
                                     TruncatedTerm(p1, warped, tree_warped, truncate, threads) +
                                     TruncatedTerm(back, p0, tree0, truncate, threads) +
                                     TruncatedTerm(p0, back, tree_back, truncate, threads);
          return std::make_pair(flow, loss);
        },
        result);
    return result;
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(teflow::plugins::Nsfp,
              teflow::Solver,
              "nsfp",
              "Neural Scene Flow Prior: per-pair forward/backward MLPs fitted to a truncated "
              "chamfer (test-time optimisation)");
