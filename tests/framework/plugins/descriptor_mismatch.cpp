// A library whose hand-written descriptor disagrees with teflow_core in one field.
#include <boost/dll/alias.hpp>

#include "teflow/core/plugin_abi.hpp"

namespace {

const TeflowPluginDescriptor* Describe() {
  static const TeflowPluginDescriptor d = {
#if defined(MISMATCH_ABI_VERSION)
    TEFLOW_PLUGIN_ABI_VERSION + 41u,
    "9.9.9",
    TEFLOW_TORCH_VERSION_MAJOR,
    TEFLOW_TORCH_VERSION_MINOR,
    TEFLOW_CXX11_ABI,
#elif defined(MISMATCH_TORCH)
    TEFLOW_PLUGIN_ABI_VERSION,
    TEFLOW_VERSION_STRING,
    TEFLOW_TORCH_VERSION_MAJOR + 1u,
    2u,
    TEFLOW_CXX11_ABI,
#else
    TEFLOW_PLUGIN_ABI_VERSION,
    TEFLOW_VERSION_STRING,
    TEFLOW_TORCH_VERSION_MAJOR,
    TEFLOW_TORCH_VERSION_MINOR,
    1 - TEFLOW_CXX11_ABI,
#endif
    "supervisor",
    "mismatched",
    "built for another core"
  };
  return &d;
}

// Must never be called: the loader rejects the descriptor first.
void Register(teflow::Registry&) { __builtin_trap(); }

}  // namespace

BOOST_DLL_ALIAS(Describe, teflow_plugin_descriptor)
BOOST_DLL_ALIAS(Register, teflow_plugin_register)
