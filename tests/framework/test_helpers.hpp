// Helpers shared by the framework tests.
#pragma once

#include <unistd.h>

#include <exception>
#include <filesystem>
#include <string>

#include "teflow/core/error.hpp"

namespace teflow::test {

/// Path of a file in tests/framework/fixtures/.
inline std::string Fixture(const std::string& name) {
  return std::string(TEFLOW_FIXTURES) + "/" + name;
}

/// An empty folder teflow_<name>_<pid> under the system's temporary folder (emptied first).
inline std::filesystem::path TempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("teflow_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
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
