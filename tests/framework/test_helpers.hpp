// Helpers shared by the framework tests.
#pragma once

#include <exception>
#include <string>

#include "teflow/core/error.hpp"

namespace teflow::test {

/// Path of a file in tests/framework/fixtures/.
inline std::string Fixture(const std::string& name) {
  return std::string(TEFLOW_FIXTURES) + "/" + name;
}

/// The message of the E that `f` throws; a marker string when it throws something else or nothing.
template <class E = ConfigError, class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<wrong exception type> ") + e.what();
  }
  return "<no exception>";
}

}  // namespace teflow::test
