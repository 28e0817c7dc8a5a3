#include "teflow/run/targets_stage.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <limits>
#include <map>
#include <memory>

#include "teflow/api/backbone.hpp"
#include "teflow/api/supervisor.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/objective_parts.hpp"
#include "teflow/run/runner.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {

namespace fs = std::filesystem;

std::vector<const Scene*> LabelledTrainScenes(const ExperimentConfig& c,
                                              const DataSplit& train,
                                              std::vector<std::unique_ptr<LabelledScene>>& labelled,
                                              bool needs_labels) {
  std::vector<const Scene*> scenes;
  const std::string folder = LabelFolder(train, c.labels().chain(), c.data().cache_dir());
  for (const auto& scene : train.scenes) {
    if (c.labels().chain().empty() || !needs_labels) {
      scenes.push_back(scene.get());
      continue;
    }
    labelled.push_back(std::make_unique<LabelledScene>(*scene, LoadSceneLabels(folder, *scene)));
    scenes.push_back(labelled.back().get());
  }
  return scenes;
}

TargetQuality MeasureTargets(Supervisor& supervisor, const TargetsRequest& request) {
  WindowOptions windows = request.windows;
  windows.with_ground_truth(true);
  std::vector<std::pair<const Scene*, int64_t>> samples;
  for (const Scene* scene : request.scenes) {
    for (int64_t t : SampleFrames(scene->size(), windows.history())) {
      if (request.max_windows > 0 && static_cast<int64_t>(samples.size()) >= request.max_windows)
        break;
      samples.emplace_back(scene, t);
    }
  }
  TargetQualityOptions options;
  options.moving_threshold = request.moving_threshold;
  TargetQualityAccumulator accumulator(options);
  ProgressBar bar("targets " + request.label, static_cast<long>(samples.size()));
  torch::NoGradGuard no_grad;
  for (const auto& [scene, t] : samples) {
    const Window with_truth = BuildWindow(*scene, t, windows);
    Batch batch;
    batch.windows = {with_truth};
    if (!request.oracle) StripGroundTruth(batch.windows.front());
    const std::vector<torch::Tensor> zero = {torch::zeros({with_truth.points.size(0), 3})};
    std::vector<ClusterSupervision> records;
    // An oracle cannot be inspected without its ground truth; the labels are still measured.
    if (!request.oracle || HasGroundTruth(with_truth)) records = supervisor.Targets(batch, zero);
    accumulator.Add(with_truth, records);
    bar.Advance(1);
  }
  bar.Finish();
  TargetQuality q = accumulator.Result();
  if (q.note.empty() && q.clusters == 0) {
    q.note = request.oracle
                 ? "supervisor/" + request.supervisor_name +
                       " is an oracle: it is trained on the ground truth itself, so it has no "
                       "per-cluster targets to measure"
                 : "supervisor/" + request.supervisor_name +
                       " reported no cluster targets (it has none, or no dynamic cluster was "
                       "labelled in these windows)";
  }
  fs::create_directories(request.dir);
  WriteFileAtomically((fs::path(request.dir) / "targets.json").string(), q.ToJson());
  TEFLOW_LOG(kInfo) << "stage targets: " << request.label << ": " << q.windows << " windows, "
                    << q.moving << " moving clusters" << (q.note.empty() ? "" : " (" + q.note + ")")
                    << " -> " << (fs::path(request.dir) / "targets.json").generic_string();
  return q;
}

TargetQuality RunTargetsStage(const VariantPlan& v,
                              const Registry& registry,
                              const std::string& dir,
                              int64_t max_windows) {
  RequireSized(v);
  const ExperimentConfig& c = v.config;
  const std::vector<ObjectivePart> parts = ObjectiveParts(c.supervisor(), v.tree);
  auto supervisor = CreateObjective(registry, parts);
  BackboneNeeds backbone_needs = BackboneNeeds::ForFrames(2);
  if (registry.Has(Backbone::kKind, c.model().name())) {
    backbone_needs =
        registry.Create<Backbone>(c.model().name(), c.model().options(), "model.name")->Needs();
  }
  const DataSplit train = OpenDataSplit(c.data(), "train");
  std::vector<std::unique_ptr<LabelledScene>> labelled;
  TargetsRequest request;
  request.supervisor_name = DescribeObjective(parts);
  request.oracle = !OracleParts(registry, parts).empty();
  request.scenes = LabelledTrainScenes(c, train, labelled, NeedsLabels(supervisor->Needs()));
  request.windows = WindowsFor(backbone_needs, supervisor->Needs());
  request.max_windows = max_windows < 0 ? c.targets().max_windows() : max_windows;
  request.moving_threshold = c.targets().moving_threshold();
  request.label = v.name;
  request.dir = dir;
  return MeasureTargets(*supervisor, request);
}

std::map<std::string, double> ReadTargetsJson(const std::string& path, std::string* note) {
  std::map<std::string, double> out;
  const ConfigNode root = ParseYaml(ReadFileText(path), path);
  if (const ConfigNode* values = root.Find("values")) {
    for (const auto& key : values->Keys()) {
      const ConfigNode& value = values->At(key);
      out[key] = value.IsScalar() ? value.AsDouble() : std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (note != nullptr) {
    const ConfigNode* n = root.Find("note");
    *note = n != nullptr && n->IsScalar() ? n->text() : "";
  }
  return out;
}

}  // namespace teflow
