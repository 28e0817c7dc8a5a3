// bench/op_families.hpp — where a pass's time goes by op family, from LibTorch's legacy profiler:
// the self time (own time less the time of the ops it calls) of every recorded op and autograd
// node, summed by family. Everything inside a `teflow::NAME` record scope (RECORD_FUNCTION in the
// sparse convolution, the fused BN + ReLU, the pillar feature net, the Δ scheme, the point head)
// counts as family NAME, and so does everything inside the autograd node of a teflow function
// (the backward of a sparse convolution or fused BN + ReLU); other ops by their name: batch norm,
// relu, add, cat, index (gather and scatter by index), mm (linear layers and products), the
// autograd node of a teflow function as its function, the rest "other". Profiling adds a few µs per
// op: shares, not absolute times.
#pragma once

#include <torch/csrc/autograd/profiler_legacy.h>

#include <map>
#include <string>
#include <vector>

namespace teflow_bench {

inline std::string OpFamily(const std::string& name) {
  if (name.rfind("teflow::", 0) == 0) return name.substr(8);
  const auto has = [&](const char* part) { return name.find(part) != std::string::npos; };
  if (has("FusedFunction") || has("GemmFunction")) return "sparse_conv";
  if (has("BatchNormReluFunction")) return "batch_norm_relu";
  if (has("batch_norm") || has("BatchNorm")) return "batch_norm";
  if (has("relu") || has("Relu") || has("threshold") || has("Threshold")) return "relu";
  if (has("cat") || has("Cat")) return "cat";
  if (has("index") || has("Index") || has("gather") || has("scatter")) return "index";
  if (has("mm") || has("Mm") || has("linear") || has("Linear")) return "mm";
  if (has("add") || has("Add")) return "add";
  return "other";
}

/// Milliseconds of self time per family of what `f()` runs (its own thread's records); with
/// `by_name`, per op or scope name instead (a teflow scope still counts as one name).
template <class F>
std::map<std::string, double> ProfileOpFamilies(F f, bool by_name = false) {
  namespace prof = torch::autograd::profiler;
  prof::enableProfilerLegacy(
      torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU));
  f();
  const prof::thread_event_lists lists = prof::disableProfilerLegacy();
  std::map<std::string, double> ms;
  struct Open {
    std::string family;
    bool scope;  // a teflow scope: everything inside is its family
    double start_us, child_us;
  };
  for (const auto& list : lists) {
    std::vector<Open> stack;
    for (const auto& e : list) {
      if (e.kind() == prof::EventKind::PushRange) {
        const std::string name = e.name();
        if (!stack.empty() && stack.back().scope) {
          stack.push_back({stack.back().family, true, e.cpuUs(), 0.0});
        } else {
          const std::string family = by_name ? name : OpFamily(name);
          // A teflow record scope, or the autograd node of a teflow function (its backward).
          const std::string kind = OpFamily(name);
          const bool scope =
              name.rfind("teflow::", 0) == 0 || kind == "sparse_conv" || kind == "batch_norm_relu";
          stack.push_back({family, scope, e.cpuUs(), 0.0});
        }
      } else if (e.kind() == prof::EventKind::PopRange && !stack.empty()) {
        const Open o = stack.back();
        stack.pop_back();
        const double total = e.cpuUs() - o.start_us;
        ms[o.family] += (total - o.child_us) * 1e-3;
        if (!stack.empty()) stack.back().child_us += total;
      }
    }
  }
  return ms;
}

}  // namespace teflow_bench
