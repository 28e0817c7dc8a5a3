// libFuzzer target: the KITTI odometry readers (calib.txt, poses.txt, times.txt and a velodyne
// .bin scan) on any bytes, split into the four files at 0xFF bytes. The sequence must open and
// read or throw DataError.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/data/kitti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  static const fs::path dir =
      fs::temp_directory_path() / ("teflow_fuzz_kitti_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "velodyne");
  std::vector<std::string> parts(1);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0xFF && parts.size() < 4) {
      parts.emplace_back();
    } else {
      parts.back().push_back(static_cast<char>(data[i]));
    }
  }
  parts.resize(4);
  const char* names[] = {"calib.txt", "poses.txt", "times.txt", "velodyne/000000.bin"};
  for (int i = 0; i < 4; ++i)
    std::ofstream(dir / names[i], std::ios::binary) << parts[static_cast<size_t>(i)];
  try {
    const teflow::KittiSequence sequence(dir.string());
    for (int64_t i = 0; i < sequence.size(); ++i) (void)sequence.Read(i);
  } catch (const teflow::DataError&) {
  }
  return 0;
}
