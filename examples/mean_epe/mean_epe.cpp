// metric/mean_epe — the mean end-point error of the residual flow over valid points, overall and
// on the points faster than `dynamic_threshold` (an example for docs/writing-a-plugin.md).
#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "teflow/api/metric.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace my_lab {

struct MeanEpeOptions {
  TEFLOW_ARG(double, dynamic_threshold) = 0.05;  // m/frame of ground-truth residual flow
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, dynamic_threshold, "m/frame; a point is dynamic at or above this");
  }
  void Validate(teflow::OptionsCheck& c) const {
    TEFLOW_REQUIRE(c, dynamic_threshold_ > 0, dynamic_threshold, "dynamic_threshold > 0");
  }
};

class MeanEpe final : public teflow::Metric {
 public:
  using Options = MeanEpeOptions;
  explicit MeanEpe(const Options& options) : options_(options) {}

  void Reset() override {
    sum_ = dynamic_sum_ = 0;
    count_ = dynamic_count_ = 0;
  }

  void Add(const teflow::MetricFrame& f) override {
    teflow::CheckMetricFrame(f, "metric/mean_epe");  // ShapeError naming the frame and tensor
    const torch::Tensor keep = teflow::FiniteAndValid(f);
    const torch::Tensor truth = (f.gt_flow - f.pose_flow).index({keep});  // residual flows
    const torch::Tensor error = (f.prediction - f.gt_flow).index({keep}).norm(2, 1);
    const torch::Tensor dynamic = truth.norm(2, 1) >= options_.dynamic_threshold();
    sum_ += error.sum().item<double>();
    count_ += error.size(0);
    dynamic_sum_ += error.index({dynamic}).sum().item<double>();
    dynamic_count_ += dynamic.sum().item<int64_t>();
  }

  std::vector<teflow::MetricValue> Values() const override {
    const auto mean = [](double s, int64_t n) {
      return n ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
    };
    return {{"mean_epe.all", mean(sum_, count_)},
            {"mean_epe.dynamic", mean(dynamic_sum_, dynamic_count_)}};
  }

  std::string Table() const override {
    std::ostringstream out;
    for (const teflow::MetricValue& v : Values()) out << v.key << "  " << v.value << "\n";
    return out.str();
  }

 private:
  Options options_;
  double sum_ = 0, dynamic_sum_ = 0;
  int64_t count_ = 0, dynamic_count_ = 0;
};

}  // namespace my_lab

TEFLOW_PLUGIN(my_lab::MeanEpe, teflow::Metric, "mean_epe", "mean EPE, all and dynamic points");
