// Labels into scene files (teflow label --into-scenes / --into-copies): every frame group gets the
// sidecar's labels under OpenSceneFlow's names and dtypes, every other dataset stays byte for byte
// as it was, relabelling does not grow a file, read-only data is refused whole, copies carry index
// files and name the scenes too short for evaluation.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <torch/torch.h>

#include <filesystem>

#include "../framework/test_helpers.hpp"
#include "h5_raw_contents.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_export.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;
using test::RawContents;
using test::RawDataset;

struct Dataset {
  fs::path root, scenes, labels;
  std::vector<std::vector<Frame>> frames;  // as written
};

// Two smoke scenes of `frame_count` frames as .h5 files, and a hand-made label sidecar for each:
// dufo = every third point, dufocluster = index mod 5 (stored int64, so the export must convert),
// cluster = index mod 7, nnd = every second point, plus a refined pose that is no OpenSceneFlow
// label.
Dataset MakeDataset(const std::string& name, int frame_count) {
  Dataset d;
  d.root =
      fs::temp_directory_path() / ("teflow_label_export_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d.root);
  d.scenes = d.root / "scenes";
  d.labels = d.root / "sidecars";
  fs::create_directories(d.scenes);
  fs::create_directories(d.labels);
  for (int s = 0; s < 2; ++s) {
    d.frames.push_back(GenerateSynthScene(SynthPresetNamed("smoke"), 5, s, frame_count));
    const std::string scene = d.frames.back().front().scene;
    WriteH5Scene((d.scenes / (scene + ".h5")).string(), d.frames.back());
    std::vector<std::string> keys;
    std::vector<std::map<std::string, torch::Tensor>> labels;
    for (const Frame& f : d.frames.back()) {
      const torch::Tensor i = torch::arange(f.size());
      keys.push_back(f.key);
      labels.push_back({{"dufo", (i % 3 == 0).to(torch::kUInt8)},
                        {"dufocluster", i % 5},
                        {"cluster", (i % 7).to(torch::kInt16)},
                        {"nnd", (i % 2 == 0).to(torch::kUInt8)},
                        {"pose_refined", torch::eye(4, torch::kFloat64)}});
    }
    WriteH5Labels((d.labels / (scene + ".h5")).string(), keys, labels);
  }
  return d;
}

DataSplit OpenFolder(const fs::path& folder, const fs::path& cache) {
  return OpenDataSplit(DataSection().source("h5:" + folder.string()).cache_dir(cache.string()),
                       "train");
}

std::vector<char> Bytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  const char* p = static_cast<const char*>(c.data_ptr());
  return std::vector<char>(p, p + c.numel() * static_cast<int64_t>(c.element_size()));
}

// What the export must have added to a file: per frame, each OpenSceneFlow label of the sidecar.
void ExpectLabelsOf(const std::map<std::string, RawDataset>& after,
                    const std::vector<Frame>& frames) {
  for (const Frame& f : frames) {
    const torch::Tensor i = torch::arange(f.size());
    const RawDataset& dufo = after.at(f.key + "/dufo");
    EXPECT_EQ(dufo.type_class, H5T_INTEGER);
    EXPECT_EQ(dufo.type_size, 1u);
    EXPECT_EQ(dufo.sign, H5T_SGN_NONE) << "dufo is uint8";
    EXPECT_EQ(dufo.dims, std::vector<hsize_t>{static_cast<hsize_t>(f.size())});
    EXPECT_EQ(dufo.bytes, Bytes((i % 3 == 0).to(torch::kUInt8)));
    const RawDataset& cluster = after.at(f.key + "/dufocluster");
    EXPECT_EQ(cluster.type_size, 2u);
    EXPECT_EQ(cluster.sign, H5T_SGN_2) << "dufocluster is int16";
    EXPECT_EQ(cluster.bytes, Bytes((i % 5).to(torch::kInt16)));
    EXPECT_EQ(after.at(f.key + "/cluster").bytes, Bytes((i % 7).to(torch::kInt16)));
    EXPECT_EQ(after.at(f.key + "/nnd").bytes, Bytes((i % 2 == 0).to(torch::kUInt8)));
    EXPECT_EQ(after.count(f.key + "/pose_refined"), 0u) << "not an OpenSceneFlow label";
  }
}

TEST(LabelExport, IntoScenesAddsTheLabelsAndLeavesEveryOtherDatasetByteForByte) {
  const Dataset d = MakeDataset("inplace", 4);
  const DataSplit split = OpenFolder(d.scenes, d.root / "cache");
  ASSERT_EQ(split.scenes.size(), 2u);
  std::vector<std::map<std::string, RawDataset>> before;
  for (const auto& scene : split.scenes)
    before.push_back(RawContents((d.scenes / (scene->name() + ".h5")).string()));
  ASSERT_EQ(before[0].count(d.frames[0][0].key + "/dufo"), 0u) << "the scene starts without labels";

  const LabelExportReport r = ExportLabelsToScenes(split, d.labels.string(), "");
  EXPECT_EQ(r.folder, split.location);
  EXPECT_EQ(r.scenes, 2);
  EXPECT_EQ(r.frames, 8);
  EXPECT_EQ(r.keys, (std::vector<std::string>{"dufo", "dufocluster", "cluster", "nnd"}));
  EXPECT_EQ(r.ssl_labels, (std::vector<std::string>{"seflow_auto", "seflowpp_auto"}));
  EXPECT_EQ(r.kept_in_sidecar, std::vector<std::string>{"pose_refined"});
  ASSERT_EQ(r.warnings.size(), 1u) << "the folder has no index_total.pkl";
  EXPECT_NE(r.warnings[0].find("index_total.pkl"), std::string::npos) << r.warnings[0];

  for (std::size_t s = 0; s < 2; ++s) {
    const std::string file = (d.scenes / (split.scenes[s]->name() + ".h5")).string();
    const auto after = RawContents(file);
    for (const auto& [key, dataset] : before[s]) {
      ASSERT_TRUE(after.count(key)) << key;
      EXPECT_TRUE(after.at(key) == dataset) << key << " changed";
    }
    EXPECT_EQ(after.size(), before[s].size() + 4 * d.frames[s].size())
        << "four labels per frame, nothing else";
    ExpectLabelsOf(after, d.frames[s]);
    // teflow's own reader sees them as the frame's labels.
    const Frame f = H5Scene(file).Read(1);
    EXPECT_TRUE(torch::equal(f.dynamic, torch::arange(f.size()) % 3 == 0));
  }
  for (const auto& e : fs::directory_iterator(d.scenes))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();

  // Again: the same labels overwrite the datasets in place, so the files keep their size.
  const std::string first = (d.scenes / (split.scenes[0]->name() + ".h5")).string();
  const auto size = fs::file_size(first);
  const auto contents = RawContents(first);
  ExportLabelsToScenes(split, d.labels.string(), "");
  EXPECT_EQ(fs::file_size(first), size);
  EXPECT_TRUE(RawContents(first) == contents);
  fs::remove_all(d.root);
}

TEST(LabelExport, ReadOnlyDataIsRefusedWholeNamingTheFolderOrFile) {
  const Dataset d = MakeDataset("readonly", 3);
  const DataSplit split = OpenFolder(d.scenes, d.root / "cache");
  const std::string first = (d.scenes / (split.scenes[0]->name() + ".h5")).string();
  const auto before = RawContents(first);
  fs::permissions(d.scenes,
                  fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                      fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const std::string folder_error =
      test::ErrorOf<DataError>([&] { ExportLabelsToScenes(split, d.labels.string(), ""); });
  fs::permissions(d.scenes, fs::perms::owner_all, fs::perm_options::add);
  EXPECT_NE(folder_error.find(d.scenes.string() + ": the scene folder is read-only"),
            std::string::npos)
      << folder_error;
  EXPECT_NE(folder_error.find("--into-copies DIR"), std::string::npos) << folder_error;
  EXPECT_TRUE(RawContents(first) == before);

  // One read-only file: refused before any scene is written (the other scene stays unlabelled too).
  const std::string second = (d.scenes / (split.scenes[1]->name() + ".h5")).string();
  const auto second_before = RawContents(second);
  fs::permissions(second, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  const std::string file_error =
      test::ErrorOf<DataError>([&] { ExportLabelsToScenes(split, d.labels.string(), ""); });
  fs::permissions(second, fs::perms::owner_write, fs::perm_options::add);
  EXPECT_NE(file_error.find(second + ": the scene file is read-only"), std::string::npos)
      << file_error;
  EXPECT_TRUE(RawContents(first) == before);
  EXPECT_TRUE(RawContents(second) == second_before);

  // Copies into the data's own folder are in-place writing under another name: refused.
  const std::string same = test::ErrorOf<DataError>(
      [&] { ExportLabelsToScenes(split, d.labels.string(), d.scenes.string()); });
  EXPECT_NE(same.find("use --into-scenes"), std::string::npos) << same;
  fs::remove_all(d.root);
}

TEST(LabelExport, CopiesKeepTheSourceAndCarryIndexFilesNamingScenesTooShortToEvaluate) {
  const Dataset d = MakeDataset("copies", 4);
  const DataSplit split = OpenFolder(d.scenes, d.root / "cache");
  const std::string source = (d.scenes / (split.scenes[0]->name() + ".h5")).string();
  const auto before = RawContents(source);
  const fs::path copies = d.root / "copies";
  const LabelExportReport r = ExportLabelsToScenes(split, d.labels.string(), copies.string());
  EXPECT_EQ(r.folder, copies.string());
  EXPECT_TRUE(RawContents(source) == before) << "copies leave the source alone";
  const auto copy = RawContents((copies / (split.scenes[0]->name() + ".h5")).string());
  for (const auto& [key, dataset] : before) EXPECT_TRUE(copy.at(key) == dataset) << key;
  ExpectLabelsOf(copy, d.frames[0]);
  EXPECT_EQ(ReadIndexPkl((copies / "index_total.pkl").string()).size(), 8u);
  EXPECT_TRUE(ReadIndexPkl((copies / "index_eval.pkl").string()).empty());
  ASSERT_EQ(r.warnings.size(), 2u) << "both 4-frame scenes are too short for an evaluated frame";
  EXPECT_NE(r.warnings[0].find("4 frames, too short for index_eval (at least 21 frames"),
            std::string::npos)
      << r.warnings[0];
  fs::remove_all(d.root);
}

TEST(LabelExport, CopiesOfScenesWithoutAFileAreWrittenInOpenSceneFlowsLayout) {
  const Dataset d = MakeDataset("memory", 3);
  std::vector<Frame> frames = d.frames[0];
  for (Frame& f : frames) f.ground_mask = torch::Tensor();  // as KITTI frames come
  DataSplit split;
  split.location = d.root.string();
  split.scenes.push_back(std::make_unique<InMemoryScene>(frames.front().scene, frames));
  const fs::path copies = d.root / "copies";
  const LabelExportReport r = ExportLabelsToScenes(split, d.labels.string(), copies.string());
  const std::string file = (copies / (frames.front().scene + ".h5")).string();
  const H5Scene copy(file);
  ASSERT_EQ(copy.size(), 3);
  const Frame f = copy.Read(1);  // the last frame has no flow
  EXPECT_TRUE(torch::equal(f.points, frames[1].points));
  EXPECT_TRUE(torch::equal(f.flow, frames[1].flow));
  EXPECT_TRUE(torch::equal(f.cluster, (torch::arange(f.size()) % 5).to(torch::kInt16)));
  EXPECT_FALSE(fs::exists(file + ".unlabelled"));
  ASSERT_GE(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no ground_mask"), std::string::npos) << r.warnings[0];
  fs::remove_all(d.root);
}

TEST(LabelExport, LabelsThatDoNotFitTheSceneAreClearErrors) {
  const Dataset d = MakeDataset("errors", 3);
  const Frame& f = d.frames[0][0];
  const std::string file = (d.scenes / (f.scene + ".h5")).string();
  const auto before = RawContents(file);
  const std::string length = test::ErrorOf<DataError>([&] {
    WriteH5LabelsIntoScene(
        file, file, {f.key}, {{{"dufo", torch::zeros({f.size() + 1}, torch::kUInt8)}}});
  });
  EXPECT_NE(length.find("group " + f.key + ": key 'dufo': a label has one value per point, (" +
                        std::to_string(f.size()) + ",)"),
            std::string::npos)
      << length;
  const std::string name = test::ErrorOf<DataError>([&] {
    WriteH5LabelsIntoScene(
        file, file, {f.key}, {{{"flow", torch::zeros({f.size()}, torch::kUInt8)}}});
  });
  EXPECT_NE(name.find("key 'flow': a label cannot use the name of a scene dataset"),
            std::string::npos)
      << name;
  const std::string group = test::ErrorOf<DataError>([&] {
    WriteH5LabelsIntoScene(file, file, {"123"}, {{{"dufo", torch::zeros({1})}}});
  });
  EXPECT_NE(group.find("group 123: no such frame group"), std::string::npos) << group;
  EXPECT_TRUE(RawContents(file) == before) << "a failed write leaves the file as it was";
  EXPECT_FALSE(fs::exists(file + ".tmp"));
  // A scene without a sidecar names the missing label file.
  const DataSplit split = OpenFolder(d.scenes, d.root / "cache");
  const std::string missing = test::ErrorOf<DataError>(
      [&] { ExportLabelsToScenes(split, (d.root / "none").string(), ""); });
  EXPECT_NE(missing.find("no labels for scene"), std::string::npos) << missing;
  fs::remove_all(d.root);
}

TEST(LabelExport, SslLabelsNeedEveryKeyOfTheirFunction) {
  EXPECT_EQ(SupportedSslLabels({"dufo", "dufocluster"}), std::vector<std::string>{"seflow_auto"});
  EXPECT_EQ(SupportedSslLabels({"dufo", "cluster", "nnd"}),
            std::vector<std::string>{"seflowpp_auto"});
  EXPECT_TRUE(SupportedSslLabels({"dufo"}).empty());
  EXPECT_TRUE(SupportedSslLabels({"dufocluster", "cluster", "nnd"}).empty());
}

}  // namespace
}  // namespace teflow
