// The label stage: the chain runs once per scene into parameter-keyed sidecars, a second run reads
// them, another option is another folder, and a chain whose link lacks its input names it.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/session.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

PluginRef Ref(const std::string& name, const std::string& options) {
  return PluginRef().name(name).options(ParseYaml(options, "test.yaml"));
}

TEST(LabelStage, RunsOnceIntoKeyedSidecarsAndReadsThemBack) {
  LoadSessionPlugins({});
  const fs::path cache = fs::temp_directory_path() / ("teflow_labels_" + std::to_string(getpid()));
  const DataSection d = DataSection()
                            .source("synth:cpu")
                            .cache_dir(cache.string())
                            .train_scenes(1)
                            .val_scenes(1)
                            .frames_per_scene(8);
  const DataSplit train = OpenDataSplit(d, "train");
  const std::vector<PluginRef> chain = {Ref("dufomap", "{}"), Ref("hdbscan", "{}")};
  const LabelStageReport first = RunLabelStage(train, chain, cache.string(), 2);
  EXPECT_EQ(first.labelled, 1);
  EXPECT_EQ(first.cached, 0);
  EXPECT_EQ(first.keys, (std::vector<std::string>{"dufo", "dufocluster"}));
  EXPECT_TRUE(fs::exists(fs::path(first.folder) / "chain.yaml"));
  const SceneLabels stored = LoadSceneLabels(first.folder, *train.scenes[0]);
  ASSERT_EQ(stored.frames.size(), 8u);
  const torch::Tensor dufo = stored.At(3, "dufo"), cluster = stored.At(3, "dufocluster");
  EXPECT_EQ(dufo.scalar_type(), torch::kUInt8);
  EXPECT_EQ(cluster.scalar_type(), torch::kInt16);
  EXPECT_EQ(dufo.size(0), train.scenes[0]->Read(3).size());
  EXPECT_GT(dufo.sum().item<int64_t>(), 0) << "the cpu preset has moving agents near the ego";
  EXPECT_TRUE(((cluster > 0) <= (dufo > 0)).all().item<bool>())
      << "only dynamic points are clustered";
  // Again: everything from the cache, same folder, same labels.
  const LabelStageReport second = RunLabelStage(train, chain, cache.string(), 2);
  EXPECT_EQ(second.cached, 1);
  EXPECT_EQ(second.labelled, 0);
  EXPECT_EQ(second.folder, first.folder);
  EXPECT_TRUE(torch::equal(LoadSceneLabels(second.folder, *train.scenes[0]).At(3, "dufo"), dufo));
  // Another option value is another cache entry.
  EXPECT_NE(LabelFolder(train, {Ref("dufomap", "{d_p: 2}"), Ref("hdbscan", "{}")}, cache.string()),
            first.folder);
  fs::remove_all(cache);
}

TEST(LabelStage, ChainErrorsNameTheLinkAndTheMissingLabel) {
  LoadSessionPlugins({});
  const fs::path cache =
      fs::temp_directory_path() / ("teflow_labels_err_" + std::to_string(getpid()));
  const DataSplit train = OpenDataSplit(DataSection()
                                            .source("synth:smoke")
                                            .cache_dir(cache.string())
                                            .train_scenes(1)
                                            .frames_per_scene(3),
                                        "train");
  try {
    RunLabelStage(train, {Ref("hdbscan", "{}")}, cache.string(), 1);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("labels.chain[0] (hdbscan) needs label 'dufo'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(RunLabelStage(train, {Ref("dufomapp", "{}")}, cache.string(), 1),
               PluginNotFoundError);
  EXPECT_THROW(LoadSceneLabels((cache / "nowhere").string(), *train.scenes[0]), DataError);
  fs::remove_all(cache);
}

TEST(LabelledScene, AttachesEachFramesLabelsAndRefusesAStaleSidecar) {
  const InMemoryScene scene("s", GenerateSynthScene(SynthPresetNamed("smoke"), 3, 0, 3));
  SceneLabels labels(3);
  for (int64_t i = 0; i < 3; ++i) {
    const int64_t n = scene.Read(i).size();
    labels.frames[static_cast<std::size_t>(i)]["dufo"] = torch::arange(n) % 2 == i % 2;
    labels.frames[static_cast<std::size_t>(i)]["dufocluster"] =
        torch::full({n}, i + 1, torch::kInt64);
  }
  const LabelledScene labelled(scene, labels);
  EXPECT_EQ(labelled.size(), 3);
  EXPECT_EQ(labelled.name(), "s");
  const Frame f = labelled.Read(1);
  ASSERT_TRUE(f.dynamic.defined() && f.cluster.defined());
  EXPECT_TRUE(f.dynamic.equal(labels.frames[1].at("dufo")));
  EXPECT_EQ(f.cluster.max().item<int64_t>(), 2);
  EXPECT_THROW(LabelledScene(scene, SceneLabels(2)), DataError);
}

}  // namespace
}  // namespace teflow
