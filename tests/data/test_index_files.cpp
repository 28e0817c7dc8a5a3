// index_total.pkl / index_eval.pkl: read Python's pickles, write ones Python reads back.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "../framework/test_helpers.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/index_files.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

std::string Fixtures() { return std::string(TEFLOW_SOURCE_DIR) + "/tests/data/fixtures"; }

TEST(IndexFiles, ReadsThePicklesPythonWrote) {
  const auto total =
      ReadIndexPkl(Fixtures() + "/index_total.pkl");  // protocol 4, memoised scene id
  ASSERT_EQ(total.size(), 3u);
  EXPECT_EQ(total[0].scene, "osf_scene");
  EXPECT_EQ(total[2].scene, "osf_scene");
  EXPECT_EQ(total[1].timestamp, "315966265359927000");
  const auto eval = ReadIndexPkl(Fixtures() + "/index_eval.pkl");
  ASSERT_EQ(eval.size(), 1u);
  EXPECT_EQ(eval[0], total[1]);
  EXPECT_EQ(BuildIndexTotal(Fixtures()), total);
  // The fixture's 3 frames of 6-8 points: margin 0, interval 2, at least 5 non-ground points.
  const auto picked = BuildIndexEval(Fixtures(), 2, 0, 5);
  ASSERT_EQ(picked.size(), 2u);
  EXPECT_EQ(picked[1].timestamp, total[2].timestamp);
  EXPECT_TRUE(BuildIndexEval(Fixtures()).empty());  // margins of 10 frames leave nothing of 3
}

TEST(IndexFiles, ScenesWithoutAnEvaluatedFrameAreNamedWithTheReason) {
  const auto none = BuildIndexEval(Fixtures());
  const auto short_scene = IndexEvalShortfalls(Fixtures(), none);
  ASSERT_EQ(short_scene.size(), 1u);
  EXPECT_EQ(
      short_scene[0].rfind("osf_scene: 3 frames, too short for index_eval (at least 21 frames", 0),
      0u)
      << short_scene[0];
  const auto sparse =
      IndexEvalShortfalls(Fixtures(), BuildIndexEval(Fixtures(), 2, 0, 100), 2, 0, 100);
  ASSERT_EQ(sparse.size(), 1u);
  EXPECT_NE(sparse[0].find("at least 100 non-ground points"), std::string::npos) << sparse[0];
  EXPECT_TRUE(
      IndexEvalShortfalls(Fixtures(), BuildIndexEval(Fixtures(), 2, 0, 5), 2, 0, 5).empty());
}

TEST(IndexFiles, WrittenIndexReadsBackHereAndInPython) {
  const std::string path =
      (fs::temp_directory_path() / ("teflow_index_" + std::to_string(getpid()) + ".pkl")).string();
  const std::vector<IndexEntry> entries = {
      {"scene-a", "100"}, {"scene-a", "200"}, {"scène-b", "300"}};
  WriteIndexPkl(path, entries);
  EXPECT_EQ(ReadIndexPkl(path), entries);
  WriteIndexPkl(path, {});
  EXPECT_TRUE(ReadIndexPkl(path).empty());
  WriteIndexPkl(path, entries);
  if (fs::exists("/usr/bin/python3")) {
    const std::string command =
        "/usr/bin/python3 -c \"import pickle,sys; d=pickle.load(open(sys.argv[1],'rb')); "
        "sys.exit(0 if d==[['scene-a','100'],['scene-a','200'],['scène-b','300']] else 1)\" " +
        path;
    EXPECT_EQ(std::system(command.c_str()), 0);
  }
  fs::remove(path);
}

TEST(IndexFiles, MalformedFilesAreClearErrors) {
  const fs::path dir = fs::temp_directory_path() / ("teflow_index_bad_" + std::to_string(getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return (dir / name).string();
  };
  auto error = [](const std::string& path) {
    try {
      ReadIndexPkl(path);
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("<no DataError>");
  };
  std::ifstream in(Fixtures() + "/index_total.pkl", std::ios::binary);
  std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(error(write("truncated.pkl", good.substr(0, 30))).find("truncated"), std::string::npos);
  EXPECT_NE(error(write("code.pkl", "cos\nsystem\n(S'echo hi'\ntR."))
                .find("unsupported pickle opcode 0x63"),
            std::string::npos);
  EXPECT_NE(error(write("triple.pkl",
                        std::string("\x80\x02](](X\x01\x00\x00\x00"
                                    "aee.",
                                    15)))
                .find("entry 0 is not a [scene_id, timestamp] pair"),
            std::string::npos);
  EXPECT_NE(error((dir / "missing.pkl").string()).find("cannot read"), std::string::npos);
  fs::remove_all(dir);
}

// Found by fuzzing (tests/fuzz/fuzz_index_pickle.cpp): a list appended into itself (a reference
// cycle that leaked) and lists nested a million deep (a recursion that would overflow the stack
// when freed) are refused as what they are, not pairs, and cost nothing.
TEST(IndexFiles, SelfContainingAndDeeplyNestedListsAreRefusedCleanly) {
  const fs::path dir =
      fs::temp_directory_path() / ("teflow_index_cycle_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string cycle = (dir / "cycle.pkl").string();
  // PROTO 2, EMPTY_LIST, MEMOIZE, MARK, BINGET 0 (the list itself), APPENDS, STOP
  std::ofstream(cycle, std::ios::binary) << std::string("\x80\x02\x5d\x94\x28\x68\x00\x65\x2e", 9);
  EXPECT_NE(test::ErrorOf<DataError>([&] {
              ReadIndexPkl(cycle);
            }).find("entry 0 is not a [scene_id, timestamp] pair"),
            std::string::npos);
  const std::string deep = (dir / "deep.pkl").string();
  const std::size_t levels = 1000000;
  std::ofstream(deep, std::ios::binary)
      << std::string("\x80\x02") + std::string(levels, ']') + std::string(levels - 1, 'a') + ".";
  EXPECT_NE(test::ErrorOf<DataError>([&] {
              ReadIndexPkl(deep);
            }).find("entry 0 is not a [scene_id, timestamp] pair"),
            std::string::npos);
  fs::remove_all(dir);
}

// Found by fuzz_index_pickle (a 10 s timeout): BINUNICODE8 with a length of 2^64 - 9 made the
// bounds check's sum wrap, and the reader went back to byte 2 and read the same opcodes forever.
TEST(IndexFiles, AStringLengthNear2To64IsTruncationNotAHang) {
  const fs::path dir =
      fs::temp_directory_path() / ("teflow_index_huge_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string huge = (dir / "huge.pkl").string();
  std::ofstream(huge, std::ios::binary)
      << std::string("\x80\x94\x8d\xf7\xff\xff\xff\xff\xff\xff\xff\x8drrrrrrrr\x01", 21);
  EXPECT_NE(test::ErrorOf<DataError>([&] { ReadIndexPkl(huge); }).find("truncated"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teflow
