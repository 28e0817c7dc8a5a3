#include "teflow/nn/conv_profile.hpp"

#include <atomic>
#include <cstdio>

#include "conv_profile_internal.hpp"

namespace teflow::sparse {
namespace {

std::atomic<bool> g_enabled{false};
std::atomic<int64_t> g_ns[5];
std::atomic<int64_t> g_macs{0};

}  // namespace

void EnableConvProfile(bool on) { g_enabled.store(on, std::memory_order_relaxed); }
bool ConvProfileEnabled() { return g_enabled.load(std::memory_order_relaxed); }

void ResetConvProfile() {
  for (auto& n : g_ns) n.store(0);
  g_macs.store(0);
}

ConvProfile ConvProfileTotals() {
  ConvProfile p;
  p.rulebook_s = static_cast<double>(g_ns[0].load()) * 1e-9;
  p.gather_s = static_cast<double>(g_ns[1].load()) * 1e-9;
  p.gemm_s = static_cast<double>(g_ns[2].load()) * 1e-9;
  p.scatter_s = static_cast<double>(g_ns[3].load()) * 1e-9;
  p.fused_s = static_cast<double>(g_ns[4].load()) * 1e-9;
  p.macs = g_macs.load();
  return p;
}

double ConvProfile::total_s() const { return rulebook_s + gather_s + gemm_s + scatter_s + fused_s; }

double ConvProfile::gflops() const {
  const double product_s = gather_s + gemm_s + scatter_s + fused_s;
  return product_s > 0 ? 2.0 * static_cast<double>(macs) / product_s * 1e-9 : 0.0;
}

std::string ConvProfile::ToText() const {
  char line[320];
  std::snprintf(line,
                sizeof line,
                "rulebooks and plans %.3f s, fused kernels %.3f s, gather %.3f s, gemm %.3f s, "
                "scatter %.3f s (%.1f useful GFLOP/s over the products)",
                rulebook_s,
                fused_s,
                gather_s,
                gemm_s,
                scatter_s,
                gflops());
  return line;
}

namespace detail {

ProfileScope::ProfileScope(ProfilePart part) : part_(part), on_(ConvProfileEnabled()) {
  if (on_) start_ = std::chrono::steady_clock::now();
}

ProfileScope::~ProfileScope() {
  if (!on_) return;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now() - start_)
                      .count();
  g_ns[static_cast<int>(part_)].fetch_add(ns, std::memory_order_relaxed);
}

void AddMacs(int64_t macs) {
  if (ConvProfileEnabled()) g_macs.fetch_add(macs, std::memory_order_relaxed);
}

}  // namespace detail
}  // namespace teflow::sparse
