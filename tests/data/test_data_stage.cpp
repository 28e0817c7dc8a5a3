// The data stage: synthetic scenes generated once into a parameter-keyed cache; h5 and kitti
// sources.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "../framework/test_helpers.hpp"
#include "kitti_sequence.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/run/data_stage.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

TEST(DataStage, SyntheticScenesAreGeneratedOnceIntoAKeyedCache) {
  const fs::path cache = fs::temp_directory_path() / ("teflow_cache_" + std::to_string(getpid()));
  DataSection d = DataSection()
                      .source("synth:smoke")
                      .cache_dir(cache.string())
                      .train_scenes(2)
                      .val_scenes(1)
                      .frames_per_scene(4);
  const DataSplit train = OpenDataSplit(d, "train");
  EXPECT_EQ(train.generated, 2);
  ASSERT_EQ(train.scenes.size(), 2u);
  EXPECT_EQ(train.scenes[0]->size(), 4);
  EXPECT_EQ(OpenDataSplit(d, "train").generated, 0);  // cached now
  const DataSplit val = OpenDataSplit(d, "val");
  ASSERT_EQ(val.scenes.size(), 1u);
  EXPECT_EQ(val.scenes[0]->name(), "scene-2");  // val scenes are other worlds than train
  // Another seed is another cache folder.
  const DataSplit other = OpenDataSplit(DataSection(d).seed(1), "train");
  EXPECT_EQ(other.generated, 2);
  EXPECT_NE(other.location, train.location);
  fs::remove_all(cache);
}

TEST(DataStage, ValFirstScenePinsTheValScenesWhateverTheTrainCount) {
  const fs::path cache =
      fs::temp_directory_path() / ("teflow_cache_val_" + std::to_string(getpid()));
  const DataSection d = DataSection()
                            .source("synth:smoke")
                            .cache_dir(cache.string())
                            .val_scenes(1)
                            .frames_per_scene(3);
  const DataSplit after_train = OpenDataSplit(DataSection(d).train_scenes(2), "val");
  EXPECT_EQ(after_train.scenes.at(0)->name(), "scene-2");  // -1: right after the train scenes
  const DataSplit pinned_2 =
      OpenDataSplit(DataSection(d).train_scenes(2).val_first_scene(5), "val");
  const DataSplit pinned_4 =
      OpenDataSplit(DataSection(d).train_scenes(4).val_first_scene(5), "val");
  EXPECT_EQ(pinned_2.scenes.at(0)->name(), "scene-5");
  EXPECT_EQ(pinned_4.scenes.at(0)->name(), "scene-5");
  EXPECT_EQ(pinned_4.generated, 0);  // the same scene file, not a new world
  EXPECT_TRUE(torch::equal(pinned_2.scenes[0]->Read(0).points, pinned_4.scenes[0]->Read(0).points));
  EXPECT_FALSE(
      torch::equal(after_train.scenes[0]->Read(0).points, pinned_2.scenes[0]->Read(0).points));
  // A val scene that is also a train scene is refused, naming the key and what is accepted.
  const std::string e = test::ErrorOf([] {
    OptionsFromConfig<DataSection>(ParseYaml("{train_scenes: 4, val_first_scene: 2}", "exp.yaml"));
  });
  EXPECT_NE(e.find("val_first_scene"), std::string::npos) << e;
  EXPECT_NE(e.find(">= train_scenes"), std::string::npos) << e;
  fs::remove_all(cache);
}

TEST(DataStage, H5AndKittiSourcesAndTheirErrors) {
  const std::string fixtures = std::string(TEFLOW_SOURCE_DIR) + "/tests/data/fixtures";
  const DataSplit h5 = OpenDataSplit(DataSection().source("h5:" + fixtures), "val");
  ASSERT_EQ(h5.scenes.size(), 1u);
  EXPECT_EQ(h5.scenes[0]->size(), 3);
  EXPECT_THROW(OpenDataSplit(DataSection().source("h5:/nonexistent"), "val"), DataError);
  EXPECT_THROW(
      OpenDataSplit(DataSection().source("h5:" + std::string(TEFLOW_SOURCE_DIR) + "/docs"), "val"),
      DataError);
  EXPECT_THROW(OpenDataSplit(DataSection().source("synth:nope"), "val"), ConfigError);
  const std::string kitti = teflow_tests::KittiSequenceDir();
  if (fs::exists(kitti)) {
    const DataSplit k = OpenDataSplit(DataSection().source("kitti:" + kitti), "train");
    EXPECT_EQ(k.scenes.at(0)->size(), 20);
  }
}

// OpenSceneFlow's dataset layout: h5:<root> reads <root>/train and <root>/val; the val split is
// evaluated on the frames of its index_eval.pkl (those with a window), and wrong layouts or
// index entries are errors naming the folder, file and entry.
TEST(DataStage, OpenSceneFlowRootServesTrainAndValAndTheEvalIndexPicksTheFrames) {
  const fs::path root = fs::temp_directory_path() / ("teflow_osf_root_" + std::to_string(getpid()));
  fs::remove_all(root);
  for (const char* split : {"train", "val"}) {
    fs::create_directories(root / split);
    for (int i = 0; i < 2; ++i) {
      const std::vector<Frame> frames =
          GenerateSynthScene(SynthPresetNamed("smoke"), split[0] == 't' ? 1 : 2, i, 6);
      WriteH5Scene((root / split / (frames.front().scene + ".h5")).string(), frames);
    }
  }
  const DataSection d = DataSection().source("h5:" + root.string());
  const DataSplit train = OpenDataSplit(d, "train"), val = OpenDataSplit(d, "val");
  EXPECT_EQ(train.location, (root / "train").string());
  EXPECT_EQ(val.location, (root / "val").string());
  ASSERT_EQ(val.scenes.size(), 2u);
  EXPECT_NE(train.scenes[0]->Read(0).points.size(0), 0);
  EXPECT_FALSE(torch::equal(train.scenes[0]->Read(0).points,
                            val.scenes[0]->Read(0).points));  // other worlds
  // No index: every frame with a window (history 2: t = 2, 3, 4 of each scene).
  EXPECT_TRUE(val.eval_index.empty());
  EXPECT_EQ(SplitEvalFrames(val, 2).size(), 6u);
  // An index: its frames only; the entry at t = 1 has no 2-frame history and is left out, with a
  // note.
  const std::string s0 = val.scenes[0]->name(), s1 = val.scenes[1]->name();
  WriteIndexPkl((root / "val/index_eval.pkl").string(),
                {{s0, val.scenes[0]->FrameKey(1)},
                 {s0, val.scenes[0]->FrameKey(3)},
                 {s1, val.scenes[1]->FrameKey(4)}});
  const DataSplit indexed = OpenDataSplit(d, "val");
  EXPECT_EQ(indexed.eval_index, (root / "val/index_eval.pkl").string());
  ASSERT_EQ(indexed.eval_frames.size(), 3u);
  std::string note;
  const std::vector<EvalFrame> frames = SplitEvalFrames(indexed, 2, 0, 0, &note);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].scene->name(), s0);
  EXPECT_EQ(frames[0].t, 3);
  EXPECT_EQ(frames[1].scene->name(), s1);
  EXPECT_EQ(frames[1].t, 4);
  EXPECT_NE(note.find("1 of the 3 frames of " + indexed.eval_index +
                      " have fewer than 2 frames before them"),
            std::string::npos)
      << note;
  EXPECT_EQ(SplitEvalFrames(indexed, 2, 0, 1).size(), 1u);  // max_frames spreads the index's frames
  // An entry naming a scene or a frame that is not there.
  WriteIndexPkl((root / "val/index_eval.pkl").string(), {{"scene-9", "0"}});
  std::string e = test::ErrorOf<DataError>([&] { OpenDataSplit(d, "val"); });
  EXPECT_NE(e.find("index_eval.pkl: entry 0 [scene-9, 0]: no scene scene-9.h5 in " +
                   (root / "val").string()),
            std::string::npos)
      << e;
  WriteIndexPkl((root / "val/index_eval.pkl").string(), {{s1, "not-a-frame"}});
  e = test::ErrorOf<DataError>([&] { OpenDataSplit(d, "val"); });
  EXPECT_NE(e.find("scene " + s1 + " has no frame group not-a-frame (its 6 frames are "),
            std::string::npos)
      << e;
  // data.val: the val split's own source (here the root), beside a synthetic train split; messages
  // name the key that was used.
  fs::remove(root / "val/index_eval.pkl");
  const fs::path cache = root / "cache";
  const DataSection mixed = DataSection()
                                .source("synth:smoke")
                                .cache_dir(cache.string())
                                .train_scenes(1)
                                .frames_per_scene(3)
                                .val("h5:" + root.string());
  EXPECT_EQ(OpenDataSplit(mixed, "val").location, (root / "val").string());
  EXPECT_EQ(OpenDataSplit(mixed, "train").scenes.at(0)->size(), 3);  // synthetic
  e = test::ErrorOf<DataError>(
      [&] { OpenDataSplit(DataSection(mixed).val("h5:" + (root / "nowhere").string()), "val"); });
  EXPECT_NE(e.find("data.val h5:" + (root / "nowhere").string() + ": no such folder"),
            std::string::npos)
      << e;
  e = test::ErrorOf(
      [&] { OptionsFromConfig<DataSection>(ParseYaml("{train: 'nfs:/data'}", "exp.yaml")); });
  EXPECT_NE(e.find("train is empty (= source), synth:<preset>, h5:<folder> or kitti:<folder>"),
            std::string::npos)
      << e;
  // A root with train/ but no val/.
  fs::remove_all(root / "val");
  e = test::ErrorOf<DataError>([&] { OpenDataSplit(d, "val"); });
  EXPECT_NE(e.find("data.source h5:" + root.string() +
                   ": an OpenSceneFlow dataset root (it has train/) without val/"),
            std::string::npos)
      << e;
  EXPECT_EQ(OpenDataSplit(d, "train").scenes.size(), 2u);  // the train split is still there
  fs::remove_all(root);
}

}  // namespace
}  // namespace teflow
