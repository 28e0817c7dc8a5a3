#include "teflow/solvers/neural_prior.hpp"

#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "teflow/core/error.hpp"

namespace teflow {

NeuralPriorImpl::NeuralPriorImpl(int64_t filter_size, int64_t layer_size, Activation activation) {
  const auto act = [&]() -> torch::nn::AnyModule {
    if (activation == Activation::kRelu) return torch::nn::AnyModule(torch::nn::ReLU());
    return torch::nn::AnyModule(torch::nn::Sigmoid());
  };
  if (layer_size >= 1) {
    layers->push_back(torch::nn::Linear(3, filter_size));
    layers->push_back(act());
    for (int64_t i = 0; i + 1 < layer_size; ++i) {
      layers->push_back(torch::nn::Linear(filter_size, filter_size));
      layers->push_back(act());
    }
    layers->push_back(torch::nn::Linear(filter_size, 3));
  } else {
    layers->push_back(torch::nn::Linear(3, 3));
  }
  register_module("layers", layers);
}

torch::Tensor NeuralPriorImpl::forward(const torch::Tensor& x) { return layers->forward(x); }

void NeuralPriorImpl::XavierInit() {
  torch::NoGradGuard no_grad;
  for (auto& p : named_parameters()) {
    if (p.key().find("weight") != std::string::npos) torch::nn::init::xavier_uniform_(p.value());
    if (p.key().find("bias") != std::string::npos) p.value().zero_();
  }
}

NeuralPrior CloneNeuralPrior(const NeuralPrior& net,
                             int64_t filter_size,
                             int64_t layer_size,
                             Activation activation) {
  NeuralPrior copy(filter_size, layer_size, activation);
  torch::NoGradGuard no_grad;
  const auto from = net->parameters();
  auto to = copy->parameters();
  for (std::size_t i = 0; i < from.size(); ++i) to[i].copy_(from[i]);
  return copy;
}

bool EarlyStopping::Step(double value) {
  if (patience_ == 0) return false;
  if (!started_) {
    started_ = true;
    best_ = value;
    return false;
  }
  if (std::isnan(value)) return true;
  if (value < best_ - min_delta_) {
    bad_ = 0;
    best_ = value;
  } else {
    ++bad_;
  }
  return bad_ >= patience_;
}

void NeuralPriorOptions::Validate(OptionsCheck& c) const {
  TEFLOW_REQUIRE(c, filter_size_ >= 1, filter_size, "filter_size >= 1");
  TEFLOW_REQUIRE(c, layer_size_ >= 0, layer_size, "layer_size >= 0");
  TEFLOW_REQUIRE(c, iterations_ >= 1, iterations, "iterations >= 1");
  TEFLOW_REQUIRE(c, lr_ > 0, lr, "lr > 0");
  TEFLOW_REQUIRE(c, min_delta_ >= 0, min_delta, "min_delta >= 0");
  TEFLOW_REQUIRE(
      c, early_patience_ >= 0, early_patience, "early_patience >= 0 (0 = never stop early)");
  c.Require(point_cloud_range_.size() == 6,
            "point_cloud_range",
            point_cloud_range_.size(),
            "six numbers");
}

void FitNeuralPrior(const std::vector<torch::Tensor>& parameters,
                    const NeuralPriorOptions& options,
                    const NeuralPriorStep& step,
                    SolverResult& result) {
  torch::AutoGradMode grad(true);
  torch::optim::Adam adam(parameters, torch::optim::AdamOptions(options.lr()).weight_decay(0.0));
  EarlyStopping early(options.early_patience(), options.min_delta());
  double best = std::numeric_limits<double>::infinity();
  result.iterations = 0;
  result.losses.clear();
  for (int64_t it = 0; it < options.iterations(); ++it) {
    adam.zero_grad();
    const auto [flow, loss] = step();
    const double value = loss.item<double>();
    result.iterations = it + 1;
    result.losses.push_back(value);
    if (value <= best) {  // never for NaN: a fit that is NaN throughout keeps the flow it was given
      best = value;
      result.flow = flow.detach().clone();
    }
    if (early.Step(value)) break;
    loss.backward();
    adam.step();
  }
}

}  // namespace teflow
