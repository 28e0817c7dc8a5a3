// Model files (best.pt, model.pt): the record of what the backbone is survives the round trip, a
// file without one reads as "none", and every broken file is a DataError naming it.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "../framework/test_helpers.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/train/model_file.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

TEST(ModelFile, RecordAndWeightsRoundTrip) {
  const fs::path dir = test::TempDir("model_file");
  torch::manual_seed(3);
  torch::nn::Linear written(4, 2);
  ModelRecord record;
  record.name = "deltaflow";
  record.options =
      ParseYaml("num_frames: 5\npoint_cloud_range: [-38.4, -38.4, -3, 38.4, 38.4, 3]\n", "test");
  record.window_history = 3;
  SaveModelFile(*written, record, (dir / "best.pt").string());
  EXPECT_FALSE(fs::exists(dir / "best.pt.tmp"));

  const ModelFile file((dir / "best.pt").string());
  const std::optional<ModelRecord>& read = file.record();
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->name, "deltaflow");
  EXPECT_EQ(read->window_history, 3);
  EXPECT_EQ(read->options.At("num_frames").AsInt(), 5);
  ASSERT_EQ(read->options.At("point_cloud_range").size(), 6u);
  EXPECT_DOUBLE_EQ(read->options.At("point_cloud_range").items()[3].AsDouble(), 38.4);
  EXPECT_EQ(read->ToYaml(), record.ToYaml());

  torch::manual_seed(4);
  torch::nn::Linear loaded(4, 2);
  ASSERT_FALSE(torch::equal(loaded->weight, written->weight));
  file.LoadWeightsInto(*loaded, "a Linear(4, 2)");
  EXPECT_TRUE(torch::equal(loaded->weight, written->weight));
  EXPECT_TRUE(torch::equal(loaded->bias, written->bias));
}

TEST(ModelFile, AFileWithoutARecordReadsAsNone) {
  const fs::path dir = test::TempDir("model_file_plain");
  torch::nn::Linear module(3, 3);
  SaveModelFile(*module, ModelRecord{}, (dir / "model.pt").string());  // no name: the weights alone
  EXPECT_FALSE(ModelFile((dir / "model.pt").string()).record().has_value());
  // ... as does a plain torch::save of the module (what LibTorch programs write).
  torch::serialize::OutputArchive archive;
  module->save(archive);
  archive.save_to((dir / "torch.pt").string());
  EXPECT_FALSE(ModelFile((dir / "torch.pt").string()).record().has_value());
}

TEST(ModelFile, BrokenFilesAreDataErrorsNamingThem) {
  const fs::path dir = test::TempDir("model_file_broken");
  const std::string missing = (dir / "missing.pt").string();
  EXPECT_NE(
      test::ErrorOf<DataError>([&] { ModelFile{missing}; }).find(missing + ": no such model file"),
      std::string::npos);
  const std::string text = (dir / "text.pt").string();
  std::ofstream(text) << "not an archive";
  EXPECT_NE(
      test::ErrorOf<DataError>([&] { ModelFile{text}; }).find(text + ": not a LibTorch model file"),
      std::string::npos);
  // Weights of another shape: the module and the file named, no c10::Error escaping.
  torch::nn::Linear small(2, 2), large(5, 5);
  ModelRecord record;
  record.name = "tiny";
  SaveModelFile(*small, record, (dir / "small.pt").string());
  const std::string message = test::ErrorOf<DataError>(
      [&] { ModelFile((dir / "small.pt").string()).LoadWeightsInto(*large, "backbone/tiny"); });
  EXPECT_NE(message.find("small.pt: its tensors do not fit backbone/tiny"), std::string::npos)
      << message;
}

}  // namespace
}  // namespace teflow
