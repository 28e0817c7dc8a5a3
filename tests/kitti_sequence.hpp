// tests/kitti_sequence.hpp — where the tests and benchmarks find the real KITTI sequence they read
// (odometry sequence 00, frames 0–19; docs/references.md says what it is and where to get it):
// $TEFLOW_KITTI_SEQUENCE, else ../shared/data/kitti-odometry-00-0000-0019 beside the repository.
// Needs TEFLOW_SOURCE_DIR (the tests' and benchmarks' compile definition).
#pragma once

#include <cstdlib>
#include <string>

namespace teflow_tests {

inline std::string KittiSequenceDir() {
  if (const char* env = std::getenv("TEFLOW_KITTI_SEQUENCE"); env && *env) return env;
  return std::string(TEFLOW_SOURCE_DIR) + "/../shared/data/kitti-odometry-00-0000-0019";
}

/// The skip message where the folder is absent.
inline std::string KittiSequenceMissing() {
  return "the KITTI odometry sequence 00 (frames 0-19) is not at " + KittiSequenceDir() +
         "; set TEFLOW_KITTI_SEQUENCE to its folder (docs/references.md says where to get it)";
}

}  // namespace teflow_tests
