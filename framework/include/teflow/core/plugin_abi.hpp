// teflow/core/plugin_abi.hpp — the plugin ABI: a plain-C descriptor plus one registration entry
// point, both exported through Boost.DLL aliases by the TEFLOW_PLUGIN macro.
//
// The loader opens a library (RTLD_NOW), reads `teflow_plugin_descriptor` — C types only — and
// compares ABI version, LibTorch major.minor and _GLIBCXX_USE_CXX11_ABI with its own before it
// touches any C++ symbol. Only then does it call `teflow_plugin_register(teflow::Registry&)`.
//
// Usage, as the last line of a plugin's registering .cpp:
//   TEFLOW_PLUGIN(FlowMagnitude, teflow::Supervisor, "flow_magnitude",
//                 "Penalty on the residual-flow magnitude (a regularizer)");
// `FlowMagnitude` must derive from the interface and have `using Options = ...;` and a constructor
// taking `const Options&`. No static initializers are involved.
//
// A plugin that reads the ground truth (a supervised loss, ground-truth labels) registers with
// TEFLOW_ORACLE_PLUGIN instead (same arguments): only oracle plugins are given the ground truth
// (SupervisorNeeds::ground_truth; segmenters otherwise see scenes without it), and every report
// row that uses one is marked.
#pragma once

#include <boost/dll/alias.hpp>
#include <cstdint>

#include "teflow/core/registry.hpp"
#include "teflow/core/version.hpp"

/// Bump whenever a public teflow/ header changes a layout or a virtual function.
#define TEFLOW_PLUGIN_ABI_VERSION 4u

#if defined(_GLIBCXX_USE_CXX11_ABI)
#define TEFLOW_CXX11_ABI _GLIBCXX_USE_CXX11_ABI
#else
#define TEFLOW_CXX11_ABI (-1)
#endif

extern "C" {
/// Plain-C description of a plugin library. Every pointer refers to a string literal.
typedef struct TeflowPluginDescriptor {
  std::uint32_t abi_version;   ///< TEFLOW_PLUGIN_ABI_VERSION at the plugin's build
  const char* teflow_version;  ///< TEFLOW_VERSION_STRING at the plugin's build
  std::uint32_t torch_major;   ///< TORCH_VERSION_MAJOR
  std::uint32_t torch_minor;   ///< TORCH_VERSION_MINOR
  std::int32_t cxx11_abi;      ///< _GLIBCXX_USE_CXX11_ABI (or -1 when not libstdc++)
  const char* kind;            ///< backbone | supervisor | segmenter | metric | solver
  const char* name;            ///< registry name (snake_case)
  const char* summary;         ///< one line for `teflow plugins`
} TeflowPluginDescriptor;
}

namespace teflow {
inline constexpr const char* kPluginDescriptorSymbol = "teflow_plugin_descriptor";
inline constexpr const char* kPluginRegisterSymbol = "teflow_plugin_register";
using PluginDescriptorFn = const TeflowPluginDescriptor*();
using PluginRegisterFn = void(Registry&);
}  // namespace teflow

#define TEFLOW_PLUGIN_WITH_ACCESS(ImplClass, InterfaceClass, plugin_name, plugin_summary, oracle) \
  namespace {                                                                                     \
  const TeflowPluginDescriptor* teflow_plugin_descriptor_impl() {                                 \
    static const TeflowPluginDescriptor descriptor = {TEFLOW_PLUGIN_ABI_VERSION,                  \
                                                      TEFLOW_VERSION_STRING,                      \
                                                      TEFLOW_TORCH_VERSION_MAJOR,                 \
                                                      TEFLOW_TORCH_VERSION_MINOR,                 \
                                                      TEFLOW_CXX11_ABI,                           \
                                                      InterfaceClass::kKind,                      \
                                                      plugin_name,                                \
                                                      plugin_summary};                            \
    return &descriptor;                                                                           \
  }                                                                                               \
  void teflow_plugin_register_impl(::teflow::Registry& registry) {                                \
    registry.Register<InterfaceClass, ImplClass>(plugin_name, plugin_summary, oracle);            \
  }                                                                                               \
  }                                                                                               \
  BOOST_DLL_ALIAS(teflow_plugin_descriptor_impl, teflow_plugin_descriptor)                        \
  BOOST_DLL_ALIAS(teflow_plugin_register_impl, teflow_plugin_register)

#define TEFLOW_PLUGIN(ImplClass, InterfaceClass, plugin_name, plugin_summary) \
  TEFLOW_PLUGIN_WITH_ACCESS(ImplClass, InterfaceClass, plugin_name, plugin_summary, false)
#define TEFLOW_ORACLE_PLUGIN(ImplClass, InterfaceClass, plugin_name, plugin_summary) \
  TEFLOW_PLUGIN_WITH_ACCESS(ImplClass, InterfaceClass, plugin_name, plugin_summary, true)
