#include "teflow/core/process_environment.hpp"

#include <unistd.h>

#include <cstdlib>

namespace teflow {

std::vector<std::pair<std::string, std::string>> ComputeEnvironmentChanges(
    const std::function<const char*(const char*)>& getenv) {
  static const std::vector<std::pair<std::string, std::string>> kWanted = {
      {"OMP_WAIT_POLICY", "PASSIVE"},
      {"MALLOC_MMAP_THRESHOLD_", "4294967296"},
      {"MALLOC_TRIM_THRESHOLD_", "4294967296"},
  };
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [name, value] : kWanted)
    if (getenv(name.c_str()) == nullptr) out.emplace_back(name, value);
  return out;
}

void PrepareComputeEnvironment(char** argv) {
  const auto changes =
      ComputeEnvironmentChanges([](const char* name) { return std::getenv(name); });
  if (changes.empty()) return;
  for (const auto& [name, value] : changes)
    if (setenv(name.c_str(), value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // exec failed (no /proc): carry on with the defaults, which are only slower.
}

}  // namespace teflow
