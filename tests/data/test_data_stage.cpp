// The data stage: synthetic scenes generated once into a parameter-keyed cache; h5 and kitti sources.
#include <gtest/gtest.h>

#include <filesystem>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/run/data_stage.hpp"
#include "../framework/test_helpers.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

TEST(DataStage, SyntheticScenesAreGeneratedOnceIntoAKeyedCache) {
  const fs::path cache = fs::temp_directory_path() / ("teflow_cache_" + std::to_string(getpid()));
  DataSection d = DataSection().source("synth:smoke").cache_dir(cache.string()).train_scenes(2).val_scenes(1).frames_per_scene(4);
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
  const fs::path cache = fs::temp_directory_path() / ("teflow_cache_val_" + std::to_string(getpid()));
  const DataSection d = DataSection().source("synth:smoke").cache_dir(cache.string()).val_scenes(1).frames_per_scene(3);
  const DataSplit after_train = OpenDataSplit(DataSection(d).train_scenes(2), "val");
  EXPECT_EQ(after_train.scenes.at(0)->name(), "scene-2");  // -1: right after the train scenes
  const DataSplit pinned_2 = OpenDataSplit(DataSection(d).train_scenes(2).val_first_scene(5), "val");
  const DataSplit pinned_4 = OpenDataSplit(DataSection(d).train_scenes(4).val_first_scene(5), "val");
  EXPECT_EQ(pinned_2.scenes.at(0)->name(), "scene-5");
  EXPECT_EQ(pinned_4.scenes.at(0)->name(), "scene-5");
  EXPECT_EQ(pinned_4.generated, 0);  // the same scene file, not a new world
  EXPECT_TRUE(torch::equal(pinned_2.scenes[0]->Read(0).points, pinned_4.scenes[0]->Read(0).points));
  EXPECT_FALSE(torch::equal(after_train.scenes[0]->Read(0).points, pinned_2.scenes[0]->Read(0).points));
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
  EXPECT_THROW(OpenDataSplit(DataSection().source("h5:" + std::string(TEFLOW_SOURCE_DIR) + "/docs"), "val"), DataError);
  EXPECT_THROW(OpenDataSplit(DataSection().source("synth:nope"), "val"), ConfigError);
  const std::string kitti = std::string(TEFLOW_SOURCE_DIR) + "/../shared/data/kitti-odometry-00-0000-0019";
  if (fs::exists(kitti)) {
    const DataSplit k = OpenDataSplit(DataSection().source("kitti:" + kitti), "train");
    EXPECT_EQ(k.scenes.at(0)->size(), 20);
  }
}

}  // namespace
}  // namespace teflow
