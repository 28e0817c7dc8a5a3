// The data stage: synthetic scenes generated once into a parameter-keyed cache; h5 and kitti sources.
#include <gtest/gtest.h>

#include <filesystem>

#include "teflow/core/error.hpp"
#include "teflow/run/data_stage.hpp"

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
