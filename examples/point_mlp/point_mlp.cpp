// backbone/point_mlp — a per-point network (an example for docs/writing-a-plugin.md). For each
// point p of frame t inside the grid (ego-compensated into frame t+1) with q its nearest point of
// frame t+1, the features [(p − centre) / half-extent, q − p, |q − p|] (7 floats) go through an
// MLP 7 → width → width → 3 with ReLUs: the residual flow. Points outside the grid get 0.
#include <torch/torch.h>

#include <vector>

#include "teflow/api/backbone.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/geometry/knn.hpp"

namespace my_lab {

struct PointMlpOptions {
  TEFLOW_ARG(int64_t, width) = 64;
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-38.4, -38.4, -3.0, 38.4, 38.4, 3.0};
  // The size each profile gives it over these defaults (teflow/run/model_sizes.hpp): the smoke
  // world is ±19.2 m; a profile it does not name (cpu, paper) keeps the defaults.
  static constexpr const char* kProfileSizes = R"(
smoke: {width: 16, point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]}
)";
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, width, "hidden width of the MLP");
    TEFLOW_FIELD(v, point_cloud_range, "[x_min, y_min, z_min, x_max, y_max, z_max] grid, metres");
  }
  void Validate(teflow::OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, width_ >= 1, width, "width >= 1");
    TEFLOW_REQUIRE(c, point_cloud_range_.size() == 6, point_cloud_range, "six numbers");
  }
};

class PointMlp final : public teflow::Backbone {
 public:
  using Options = PointMlpOptions;
  explicit PointMlp(const Options& options) : options_(options) {
    const int64_t w = options.width();
    mlp_ = register_module("mlp",
                           torch::nn::Sequential(torch::nn::Linear(7, w),
                                                 torch::nn::ReLU(),
                                                 torch::nn::Linear(w, w),
                                                 torch::nn::ReLU(),
                                                 torch::nn::Linear(w, 3)));
    const std::vector<double>& r = options.point_cloud_range();
    low_ = torch::tensor({r[0], r[1], r[2]}, torch::kFloat32);
    high_ = torch::tensor({r[3], r[4], r[5]}, torch::kFloat32);
  }

  teflow::BackboneNeeds Needs() const override {  // frames t and t+1, cropped to the grid
    return teflow::BackboneNeeds::ForFrames(2, options_.point_cloud_range());
  }

  std::vector<torch::Tensor> Forward(const teflow::Batch& batch) override {
    const torch::Device device = ParameterDevice();
    std::vector<torch::Tensor> flows;
    for (const teflow::Window& window : batch.windows) {
      const torch::Tensor p = window.points;  // [N, 3] float32, CPU
      const torch::Tensor next = teflow::RequireFrame(window, 1, "backbone/point_mlp").points;
      const torch::Tensor inside = ((p >= low_) & (p < high_)).all(1);  // [N] bool
      torch::Tensor flow =
          torch::zeros({p.size(0), 3}, torch::dtype(torch::kFloat32).device(device));
      if (next.size(0) > 0 && inside.any().item<bool>()) {
        const torch::Tensor kept = p.index({inside});
        const torch::Tensor q = next.index({teflow::NearestNeighbors(kept, next).index.squeeze(1)});
        const torch::Tensor offset = q - kept;
        const torch::Tensor features = torch::cat(
            {(kept - (low_ + high_) / 2) / ((high_ - low_) / 2), offset, offset.norm(2, 1, true)},
            1);
        flow = flow.index_put({inside.to(device)}, mlp_->forward(features.to(device)));
      }
      flows.push_back(flow);
    }
    return flows;
  }

 private:
  Options options_;
  torch::nn::Sequential mlp_{nullptr};
  torch::Tensor low_, high_;  // [3] float32 grid corners
};

}  // namespace my_lab

TEFLOW_PLUGIN(my_lab::PointMlp,
              teflow::Backbone,
              "point_mlp",
              "per-point MLP on each point's nearest next-frame neighbour (an example)");
