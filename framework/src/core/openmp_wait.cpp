#include "teflow/core/openmp_wait.hpp"

#include <unistd.h>

#include <cstdlib>

namespace teflow {

void UsePassiveOpenMpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  execv("/proc/self/exe", argv);
  // exec failed (no /proc): carry on with the default policy, which is only slower.
}

}  // namespace teflow
