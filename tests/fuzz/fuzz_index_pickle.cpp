// libFuzzer target: the restricted unpickler of OpenSceneFlow's index files (ReadIndexPkl) on any
// bytes. It must return entries or throw DataError; never crash, hang or execute anything.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "teflow/core/error.hpp"
#include "teflow/data/index_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/teflow_fuzz_index_" + std::to_string(getpid()) + ".pkl";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const auto entries = teflow::ReadIndexPkl(path);
    // What was read writes back and reads again as the same entries.
    teflow::WriteIndexPkl(path + ".out", entries);
    if (!(teflow::ReadIndexPkl(path + ".out") == entries)) __builtin_trap();
  } catch (const teflow::DataError&) {
  }
  return 0;
}
