// teflow/solvers/neural_prior.hpp — the pieces NSFP (Li et al., NeurIPS 2021) and FastNSF (Li et
// al., ICCV 2023) share, as OpenSceneFlow's src/models/basic/nsfp_module.py defines them:
//
//   NeuralPrior: the coordinate MLP f(x) = W_L σ(… σ(W_1 σ(W_0 x + b_0) + b_1) …) + b_L,
//     x [N, 3] float32 → flow [N, 3] float32; layer_size ≥ 1 hidden layers of width filter_size
//     (input 3 → F, then layer_size − 1 layers F → F, then F → 3), σ = ReLU or sigmoid.
//     layer_size 0: one Linear(3 → 3). Default initialisation is LibTorch's Linear one (the same
//     as PyTorch's, what NSFP uses); XavierInit() is FastNSF's init_weights (Xavier-uniform
//     weights, zero bias).
//   EarlyStopping (mode min, absolute min_delta): step(v) is false for the first value; then a
//     NaN stops; v < best − min_delta resets the count and becomes the best; otherwise the count
//     grows and the run stops once it reaches `patience`. patience 0 never stops.
//   NeuralPriorOptions: the options both solvers share (the reference's defaults), visited by
//     each solver's own options struct before its own keys.
//   FitNeuralPrior: the loop both run — every iteration evaluate (flow, loss) = step(); keep the
//     flow of the lowest loss so far (≤; the first always); early stopping on the loss; then
//     backward and one Adam step (lr, no weight decay) on `parameters`; at most `iterations`.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "teflow/api/solver.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"

namespace teflow {

/// The activation after every hidden layer of the neural prior.
enum class Activation { kRelu, kSigmoid };
TEFLOW_ENUM_NAMES(Activation, {Activation::kRelu, "relu"}, {Activation::kSigmoid, "sigmoid"})

struct TEFLOW_API NeuralPriorOptions {
  TEFLOW_ARG(int64_t, filter_size) = 128;
  TEFLOW_ARG(int64_t, layer_size) = 8;
  TEFLOW_ARG(Activation, act_fn) = Activation::kRelu;
  TEFLOW_ARG(int64_t, iterations) = 5000;
  TEFLOW_ARG(double, lr) = 8e-3;
  TEFLOW_ARG(double, min_delta) = 5e-5;
  TEFLOW_ARG(int64_t, early_patience) = 30;
  TEFLOW_ARG(std::vector<double>, point_cloud_range) = {-51.2, -51.2, -3.0, 51.2, 51.2, 3.0};
  // The size each profile gives NSFP and FastNSF as an experiment's model, over the defaults
  // above (teflow/run/model_sizes.hpp): the range of the profile's backbones, so that every row
  // of a comparison fits the same points; smoke stops after 20 iterations.
  static constexpr const char* kProfileSizes = R"(
smoke: {iterations: 20, point_cloud_range: [-19.2, -19.2, -3.0, 19.2, 19.2, 3.0]}
cpu: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}
paper: {point_cloud_range: [-38.4, -38.4, -3.0, 38.4, 38.4, 3.0]}
)";

  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, filter_size, "width of every hidden layer");
    TEFLOW_FIELD(v, layer_size, "hidden layers of each MLP (the reference's 8)");
    TEFLOW_ENUM(v, act_fn, "activation after every hidden layer");
    TEFLOW_FIELD(v, iterations, "at most this many Adam steps per pair (itr_num)");
    TEFLOW_FIELD(v, lr, "Adam learning rate");
    TEFLOW_FIELD(v, min_delta, "an iteration improves when the loss drops by more than this");
    TEFLOW_FIELD(
        v, early_patience, "stop after this many iterations without improvement (0 = never)");
    TEFLOW_FIELD(
        v, point_cloud_range, "crop of both frames [xmin, ymin, zmin, xmax, ymax, zmax] (m)");
  }
  void Validate(OptionsCheck& c) const;
};

/// One iteration's forward pass: the flow of P0 ([N, 3], differentiable) and the loss ([]).
using NeuralPriorStep = std::function<std::pair<torch::Tensor, torch::Tensor>()>;

/// The shared optimisation loop (above): sets result.iterations and result.losses, and
/// result.flow to the kept flow (detached) unless every loss was NaN (then it is left as it was).
TEFLOW_API void FitNeuralPrior(const std::vector<torch::Tensor>& parameters,
                               const NeuralPriorOptions& options,
                               const NeuralPriorStep& step,
                               SolverResult& result);

class TEFLOW_API NeuralPriorImpl : public torch::nn::Module {
 public:
  NeuralPriorImpl(int64_t filter_size, int64_t layer_size, Activation activation);
  torch::Tensor forward(const torch::Tensor& x);
  /// FastNSF's init_weights: xavier_uniform_ on every weight, biases 0.
  void XavierInit();
  torch::nn::Sequential layers;
};
TORCH_MODULE(NeuralPrior);

/// An independent copy of `net` (same architecture, same parameter values): NSFP's
/// copy.deepcopy(net) for the backward network.
TEFLOW_API NeuralPrior CloneNeuralPrior(const NeuralPrior& net,
                                        int64_t filter_size,
                                        int64_t layer_size,
                                        Activation activation);

class TEFLOW_API EarlyStopping {
 public:
  EarlyStopping(int64_t patience, double min_delta) : patience_(patience), min_delta_(min_delta) {}
  /// True when the optimisation should stop after this value.
  bool Step(double value);
  int64_t bad_steps() const { return bad_; }

 private:
  int64_t patience_;
  double min_delta_;
  bool started_ = false;
  double best_ = 0.0;
  int64_t bad_ = 0;
};

}  // namespace teflow
