#include "teflow/run/label_stage.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/dist/shard.hpp"

namespace fs = std::filesystem;

namespace teflow {
namespace {

// Bump when stored labels change meaning, so old sidecars are not reused.
constexpr int kLabelStageVersion = 1;

std::string ChainYaml(const DataSplit& split, const std::vector<PluginRef>& chain) {
  std::ostringstream s;
  s << "# label chain (teflow label stage v" << kLabelStageVersion << ")\ndata: " << split.location
    << "\nchain:\n";
  for (const PluginRef& ref : chain) {
    const ConfigNode resolved =
        Registry::Global().Find(Segmenter::kKind, ref.name()).resolve_options(ref.options());
    s << "  - name: " << ref.name() << "\n    options: " << resolved.ToFlow() << "\n";
  }
  return s.str();
}

std::string SceneLine(const Scene& scene, const SceneLabels& labels) {
  double points = 0, dynamic = 0, clusters = 0;
  for (const auto& frame : labels.frames) {
    // The labels training reads: SeFlow++'s when the chain made them, else dufo and dufocluster.
    if (const auto seflowpp = frame.find("seflowpp_auto"); seflowpp != frame.end()) {
      const torch::Tensor ids = seflowpp->second.to(torch::kInt64);
      points += static_cast<double>(ids.size(0));
      dynamic += (ids > 0).sum().item<double>();
      clusters += static_cast<double>(std::get<0>(at::_unique(ids.masked_select(ids > 0))).numel());
      continue;
    }
    const auto dufo = frame.find("dufo");
    if (dufo != frame.end()) {
      points += static_cast<double>(dufo->second.size(0));
      dynamic += dufo->second.to(torch::kDouble).sum().item<double>();
    }
    const auto cluster = frame.find("dufocluster");
    if (cluster != frame.end() && cluster->second.numel() > 0)
      clusters += cluster->second.max().item<double>();
  }
  char line[256];
  if (points == 0 && !labels.frames.empty() &&
      !labels.frames.front().empty()) {  // no dynamic labels: name the keys
    std::string keys;
    for (const auto& [key, value] : labels.frames.front()) keys += (keys.empty() ? "" : ", ") + key;
    std::snprintf(line,
                  sizeof line,
                  "%s: %zu frames, labels %s",
                  scene.name().c_str(),
                  labels.frames.size(),
                  keys.c_str());
    return line;
  }
  const double frames = static_cast<double>(std::max<std::size_t>(1, labels.frames.size()));
  std::snprintf(line,
                sizeof line,
                "%s: %zu frames, %.0f points per frame, %.2f %% dynamic, %.1f clusters per frame",
                scene.name().c_str(),
                labels.frames.size(),
                points / frames,
                points > 0 ? 100 * dynamic / points : 0.0,
                clusters / frames);
  return line;
}

// Refined poses (when a link produced "pose_refined") as KITTI-style text: per frame the first
// three rows of the 4x4 sensor -> world matrix, 12 numbers.
void WritePosesText(const fs::path& path, const SceneLabels& labels) {
  std::string text;
  for (const auto& frame : labels.frames) {
    const auto it = frame.find("pose_refined");
    if (it == frame.end()) return;
    const auto a = it->second.accessor<double, 2>();
    char line[400];
    int used = 0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        used +=
            std::snprintf(line + used, sizeof line - used, "%s%.9e", (r || c) ? " " : "", a[r][c]);
    text += std::string(line) + "\n";
  }
  if (!text.empty()) WriteFileAtomically(path.string(), text);
}

// What a segmenter that is not an oracle is given: the scene with every ground-truth field of its
// frames cleared (flow, validity, classes, instances, eval mask and the synthetic world's hit
// kinds), so a self-supervised label can never read the answer.
class GroundTruthFreeScene final : public Scene {
 public:
  explicit GroundTruthFreeScene(const Scene& scene) : scene_(scene) {}
  std::string name() const override { return scene_.name(); }
  int64_t size() const override { return scene_.size(); }
  std::string FrameKey(int64_t index) const override { return scene_.FrameKey(index); }
  Frame Read(int64_t index) const override {
    Frame f = scene_.Read(index);
    f.flow = f.flow_is_valid = f.flow_category = f.instance_id = f.eval_mask = torch::Tensor();
    f.extra.erase("synth_hit");
    return f;
  }

 private:
  const Scene& scene_;
};

struct ChainLink {
  std::shared_ptr<Segmenter> segmenter;
  bool oracle = false;  // registered with TEFLOW_ORACLE_PLUGIN: sees the ground truth
};

// The chain's segmenters, checking that every consumed key is produced by an earlier link;
// `keys` receives the produced keys in order.
std::vector<ChainLink> BuildChain(const std::vector<PluginRef>& chain,
                                  std::vector<std::string>& keys) {
  std::vector<ChainLink> links;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const std::string context = "labels.chain[" + std::to_string(i) + "]";
    const bool oracle =
        Registry::Global().Find(Segmenter::kKind, chain[i].name(), context).info.oracle;
    auto link = Registry::Global().Create<Segmenter>(chain[i].name(), chain[i].options(), context);
    for (const std::string& key : link->Consumes()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        throw ConfigError("labels.chain[" + std::to_string(i) + "] (" + chain[i].name() +
                          ") needs label '" + key +
                          "', which no earlier link produces (earlier links produce: " +
                          (keys.empty() ? std::string("nothing") : JoinNames(keys)) + ")");
      }
    }
    for (const std::string& key : link->Produces()) keys.push_back(key);
    links.push_back({std::move(link), oracle});
  }
  return links;
}

// Every link over one scene; progress per link into `bar` when given.
SceneLabels RunChain(const Scene& scene,
                     const std::vector<ChainLink>& links,
                     const std::vector<PluginRef>& chain,
                     int threads,
                     ProgressBar* bar) {
  SceneLabels labels(scene.size());
  const GroundTruthFreeScene without_ground_truth(scene);
  for (std::size_t l = 0; l < links.size(); ++l) {
    SegmenterContext context;
    context.threads = threads;
    if (bar != nullptr) {
      context.progress = [&, l](int64_t done, int64_t total) {
        const long target =
            static_cast<long>(l) * 100 + static_cast<long>(total > 0 ? 100 * done / total : 100);
        if (target > bar->done()) bar->Advance(target - bar->done(), chain[l].name());
      };
    }
    links[l].segmenter->Label(links[l].oracle ? scene : without_ground_truth, labels, context);
  }
  return labels;
}

}  // namespace

SceneLabels LabelScene(const Scene& scene, const std::vector<PluginRef>& chain, int threads) {
  std::vector<std::string> keys;
  return RunChain(scene, BuildChain(chain, keys), chain, threads, nullptr);
}

void AttachLabels(std::vector<Frame>& frames, const SceneLabels& labels) {
  for (std::size_t i = 0; i < frames.size() && i < labels.frames.size(); ++i)
    AttachFrameLabels(frames[i], labels.frames[i]);
}

std::string LabelFolder(const DataSplit& split,
                        const std::vector<PluginRef>& chain,
                        const std::string& cache_dir) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016zx", std::hash<std::string>{}(ChainYaml(split, chain)));
  return (fs::path(cache_dir) / ("labels-" + std::string(hex).substr(0, 10))).string();
}

LabelStageReport RunLabelStage(const DataSplit& split,
                               const std::vector<PluginRef>& chain,
                               const std::string& cache_dir,
                               int threads,
                               ProcessGroup* group) {
  LabelStageReport report;
  report.folder = LabelFolder(split, chain, cache_dir);
  report.scenes = static_cast<int64_t>(split.scenes.size());
  report.ranks = group ? group->world_size() : 1;
  const int rank = group ? group->rank() : 0;
  const std::vector<ChainLink> links = BuildChain(chain, report.keys);
  const auto sidecar = [&](const Scene& scene) {
    return fs::path(report.folder) / (scene.name() + ".h5");
  };
  // Which scenes need labels, seen by every rank before any rank writes one; then shared out.
  std::vector<std::size_t> pending;
  std::vector<int64_t> frames;
  for (std::size_t i = 0; i < split.scenes.size(); ++i) {
    const std::string file = sidecar(*split.scenes[i]).string();
    const std::string why = WhyH5FileDoesNotOpen(file);
    if (why.empty()) continue;
    // A sidecar that does not open is derived data the chain makes again (rank 0 warns; every
    // rank sees the same and agrees).
    if (rank == 0 && fs::exists(file)) {
      TEFLOW_LOG(kWarn) << "labels: cached sidecar " << why << "; labelling again";
    }
    pending.push_back(i);
    frames.push_back(split.scenes[i]->size());
  }
  if (rank == 0) {
    fs::create_directories(report.folder);
    WriteFileAtomically((fs::path(report.folder) / "chain.yaml").string(), ChainYaml(split, chain));
  }
  if (group) group->Barrier(kStageWait);
  const std::vector<int> owner = ShareByCost(frames, report.ranks);
  std::vector<int> labelled_by(split.scenes.size(), -1);
  std::vector<std::string> lines(split.scenes.size());  // of the scenes labelled here, from memory
  for (std::size_t p = 0; p < pending.size(); ++p) {
    const Scene& scene = *split.scenes[pending[p]];
    labelled_by[pending[p]] = owner[p];
    if (owner[p] != rank) continue;
    ThrowIfStopRequested("labels of " + scene.name(),
                         "the scenes labelled so far are kept; --resume goes on from there");
    ProgressBar::Options bar_options;
    if (rank != 0)
      bar_options.stream = nullptr;  // rank 0 draws its share; the others' scenes are in its report
    ProgressBar bar("labels " + scene.name(), static_cast<long>(links.size()) * 100, bar_options);
    const SceneLabels labels = RunChain(scene, links, chain, threads, &bar);
    bar.Finish();
    WritePosesText(fs::path(report.folder) / (scene.name() + ".poses.txt"), labels);
    WriteH5Labels(sidecar(scene).string(), FrameKeys(scene), labels.frames);
    lines[pending[p]] = SceneLine(scene, labels);
    ++report.labelled_here;
  }
  report.labelled = static_cast<int64_t>(pending.size());
  report.cached = report.scenes - report.labelled;
  if (group) group->Barrier(kStageWait);  // every share written
  for (std::size_t i = 0; i < split.scenes.size(); ++i) {
    const Scene& scene = *split.scenes[i];
    if (!lines[i].empty()) {
      report.scene_lines.push_back(lines[i]);
      continue;
    }
    if (rank != 0) continue;  // rank 0 reports the cached scenes and the other ranks' shares
    if (!fs::exists(sidecar(scene))) {
      throw DataError(
          sidecar(scene).string() + ": rank " + std::to_string(labelled_by[i]) +
          " labelled scene " + scene.name() +
          " but its sidecar is not in the folder rank 0 sees: data.cache_dir must be a folder "
          "every rank shares (one machine, or a shared filesystem)");
    }
    report.scene_lines.push_back(SceneLine(scene, LoadSceneLabels(report.folder, scene)));
  }
  return report;
}

SceneLabels LoadSceneLabels(const std::string& folder, const Scene& scene) {
  const fs::path file = fs::path(folder) / (scene.name() + ".h5");
  if (!fs::exists(file))
    throw DataError(file.string() + ": no labels for scene " + scene.name() +
                    " (run the label stage)");
  SceneLabels labels;
  labels.frames = ReadH5Labels(file.string(), FrameKeys(scene));
  return labels;
}

}  // namespace teflow
