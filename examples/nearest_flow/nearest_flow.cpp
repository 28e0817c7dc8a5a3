// solver/nearest_flow — the nearest-neighbour baseline (an example for docs/writing-a-plugin.md):
// each point p of frame t (ego-compensated into frame t+1) moves to its nearest point q of frame
// t+1, residual flow q − p, when q is within `max_distance`; farther points keep the ego motion
// (residual 0). No fitting: a closed-form solver, iterations 0.
#include <torch/torch.h>

#include <vector>

#include "teflow/api/solver.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/knn.hpp"

namespace my_lab {

struct NearestFlowOptions {
  TEFLOW_ARG(double, max_distance) = 1.0;  // m; farther neighbours are not matches
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-38.4, -38.4, -3.0, 38.4, 38.4, 3.0};
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, max_distance, "m; a point with no neighbour this close keeps the ego motion");
    TEFLOW_FIELD(v, point_cloud_range, "[x_min, y_min, z_min, x_max, y_max, z_max] crop, metres");
  }
  void Validate(teflow::OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, max_distance_ > 0, max_distance, "max_distance > 0");
    TEFLOW_REQUIRE(c, point_cloud_range_.size() == 6, point_cloud_range, "six numbers");
  }
};

class NearestFlow final : public teflow::Solver {
 public:
  using Options = NearestFlowOptions;
  explicit NearestFlow(const Options& options) : options_(options) {}

  teflow::SolverNeeds Needs() const override {  // frames {t, t+1}, both cropped
    return teflow::SolverNeeds::Cropped(options_.point_cloud_range());
  }

  teflow::SolverResult Solve(const teflow::Window& window,
                             const teflow::SolverContext& context) override {
    torch::Tensor p0, p1;    // [N, 3] frame t in frame t+1's coordinates, [M, 3] frame t+1
    teflow::SolverResult r;  // r.flow: zeros, the ego-motion answer
    if (!teflow::SolverPairInputs(window, "solver/nearest_flow", p0, p1, r)) return r;
    const double d = options_.max_distance();
    const teflow::KdTree tree(p1);
    const teflow::KnnResult nearest = tree.NearestWithin(p0, d * d, context.threads);
    const torch::Tensor index = nearest.index.squeeze(1);  // [N] int64, −1 where none is close
    const torch::Tensor matched = index >= 0;
    r.flow.index_put_({matched}, p1.index({index.index({matched})}) - p0.index({matched}));
    return r;
  }

 private:
  Options options_;
};

}  // namespace my_lab

TEFLOW_PLUGIN(my_lab::NearestFlow,
              teflow::Solver,
              "nearest_flow",
              "nearest-neighbour flow: each point moves to its nearest next-frame point");
