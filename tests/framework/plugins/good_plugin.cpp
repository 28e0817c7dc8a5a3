// A minimal working plugin: supervisor/test_good (for the loader tests).
#include "teflow/api/supervisor.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace {

struct GoodOptions {
  TEFLOW_ARG(double, scale) = 2.0;
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, scale, "multiplies the flow sum");
  }
};

class Good final : public teflow::Supervisor {
 public:
  using Options = GoodOptions;
  explicit Good(const Options& o) : options_(o) {}
  teflow::SupervisorNeeds Needs() const override { return {}; }
  std::vector<teflow::LossTerm> Compute(const teflow::Batch&,
                                        const std::vector<torch::Tensor>& flow) override {
    teflow::LossTerm t;
    t.name = "sum";
    t.value = flow.at(0).sum() * options_.scale();
    return {t};
  }

 private:
  Options options_;
};

}  // namespace

TEFLOW_PLUGIN(Good, teflow::Supervisor, "test_good", "a working test plugin");
