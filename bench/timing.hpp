// bench/timing.hpp — the two helpers the plain benchmark programs share: the wall time of a call
// and the median of repeated measurements.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace teflow_bench {

/// The upper median (the element at size / 2 after sorting); NaN for no values.
inline double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Seconds `f()` took on the steady clock.
template <class F>
double Seconds(F f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace teflow_bench
