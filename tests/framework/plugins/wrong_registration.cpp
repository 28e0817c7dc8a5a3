// Descriptor says supervisor/declared_name; the entry point registers supervisor/other_name.
#include <boost/dll/alias.hpp>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace {

struct NoOptions {
  template <class V>
  void Visit(V&) {}
};

class Other final : public teflow::Supervisor {
 public:
  using Options = NoOptions;
  explicit Other(const Options&) {}
  teflow::SupervisorNeeds Needs() const override { return {}; }
  std::vector<teflow::LossTerm> Compute(const teflow::Batch&,
                                        const std::vector<torch::Tensor>&) override {
    return {};
  }
};

const TeflowPluginDescriptor* Describe() {
  static const TeflowPluginDescriptor d = {TEFLOW_PLUGIN_ABI_VERSION,
                                           TEFLOW_VERSION_STRING,
                                           TEFLOW_TORCH_VERSION_MAJOR,
                                           TEFLOW_TORCH_VERSION_MINOR,
                                           TEFLOW_CXX11_ABI,
                                           "supervisor",
                                           "declared_name",
                                           "mislabelled"};
  return &d;
}
void Register(teflow::Registry& r) { r.Register<teflow::Supervisor, Other>("other_name", "x"); }

}  // namespace

BOOST_DLL_ALIAS(Describe, teflow_plugin_descriptor)
BOOST_DLL_ALIAS(Register, teflow_plugin_register)
