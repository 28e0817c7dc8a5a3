#include "teflow/eval/stored_predictions.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

#include "teflow/core/error.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"

namespace fs = std::filesystem;

namespace teflow {
namespace {

struct Target {
  std::string scene;
  int64_t frame = 0;
};

torch::Tensor PredictionOf(const Frame& f, const H5Scene& scene, const std::string& key) {
  if (key == "flow") return f.flow;
  const auto it = f.extra.find(key);
  if (it != f.extra.end()) return it->second;
  std::vector<std::string> candidates;
  for (const auto& [name, t] : f.extra) {
    if (t.dim() == 2 && t.size(0) == f.size() && t.size(1) == 3) candidates.push_back(name);
  }
  std::string msg =
      scene.path() + ", frame group " + f.key + ": no dataset '" + key + "' (the prediction key). ";
  msg += candidates.empty()
             ? std::string(
                   "This frame stores no [N, 3] dataset besides the ground truth 'flow'; "
                   "write predictions with OpenSceneFlow's save.py or WriteH5Prediction.")
             : "[N, 3] datasets here: " + JoinNames(candidates) + DidYouMean(key, candidates);
  throw DataError(msg);
}

}  // namespace

std::vector<MetricRequest> ParseMetricList(const std::string& list) {
  std::vector<MetricRequest> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    std::string name = list.substr(start, comma - start);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    if (name.empty())
      throw ConfigError("--metrics '" + list +
                        "': empty metric name (expected e.g. threeway_epe,bucketed_epe)");
    out.push_back({name});
    start = comma + 1;
  }
  return out;
}

EvalReport EvaluateStoredPredictions(const StoredEvalRequest& request) {
  if (request.prediction.empty())
    throw ConfigError("the prediction key is empty (expected an h5 dataset name, e.g. teflow)");
  if (!fs::is_directory(request.folder))
    throw DataError(request.folder + ": not a folder of .h5 scene files");
  std::map<std::string, std::unique_ptr<H5Scene>> scenes;
  for (const auto& entry : fs::directory_iterator(request.folder)) {
    if (entry.path().extension() == ".h5") {
      auto scene = std::make_unique<H5Scene>(entry.path().string());
      const std::string name = scene->name();
      scenes.emplace(name, std::move(scene));
    }
  }
  if (scenes.empty()) throw DataError(request.folder + ": no .h5 scene files");

  if (request.metrics.empty())
    throw ConfigError("no metric plugin named (expected e.g. threeway_epe,bucketed_epe)");
  Evaluator evaluator(request.metrics);
  std::string index_path = request.index;
  if (index_path.empty() && fs::exists(fs::path(request.folder) / "index_eval.pkl")) {
    index_path = (fs::path(request.folder) / "index_eval.pkl").string();
  }
  std::vector<Target> targets;
  int64_t skipped_last = 0;
  if (!index_path.empty()) {
    for (const IndexEntry& e : ReadIndexPkl(index_path)) {
      const auto it = scenes.find(e.scene);
      if (it == scenes.end()) {
        throw DataError(index_path + ": entry [" + e.scene + ", " + e.timestamp +
                        "] names scene '" + e.scene + "', which has no .h5 file in " +
                        request.folder);
      }
      const auto& keys = it->second->frame_keys();
      const auto pos = std::find(keys.begin(), keys.end(), e.timestamp);
      if (pos == keys.end()) {
        throw DataError(index_path + ": entry [" + e.scene + ", " + e.timestamp +
                        "]: " + it->second->path() + " has no frame group '" + e.timestamp + "'");
      }
      const int64_t frame = pos - keys.begin();
      if (frame + 1 >= static_cast<int64_t>(keys.size())) {
        ++skipped_last;
        continue;
      }
      targets.push_back({e.scene, frame});
    }
  } else {
    for (const auto& [name, scene] : scenes)
      for (int64_t i = 0; i + 1 < scene->size(); ++i) targets.push_back({name, i});
  }
  if (skipped_last > 0) {
    evaluator.Note(std::to_string(skipped_last) + " index entr" +
                   (skipped_last == 1 ? "y is the last frame" : "ies are last frames") +
                   " of a scene (no next pose): skipped");
  }
  if (targets.empty()) {
    throw DataError(
        index_path.empty()
            ? request.folder + ": no scene has two or more frames to evaluate"
            : index_path +
                  " lists no evaluable frame (an empty list, or only last frames of "
                  "scenes); pass another --index, or remove it to evaluate every frame with "
                  "ground truth");
  }

  ProgressBar bar("eval " + request.prediction, static_cast<long>(targets.size()));
  int64_t without_gt = 0;
  // Consecutive targets share a frame (t+1 of one is t of the next): keep the last one read.
  std::string cached_scene;
  int64_t cached_index = -1;
  Frame cached;
  auto read = [&](const H5Scene& scene, const std::string& name, int64_t index) {
    if (name != cached_scene || index != cached_index) {
      cached = scene.Read(index);
      cached_scene = name;
      cached_index = index;
    }
    return cached;
  };
  for (const Target& t : targets) {
    const H5Scene& scene = *scenes.at(t.scene);
    const Frame f = read(scene, t.scene, t.frame);
    if (!f.flow.defined()) {
      if (!index_path.empty()) {
        throw DataError(scene.path() + ", frame group " + f.key + " (listed in " + index_path +
                        ") has no ground-truth flow");
      }
      ++without_gt;
      bar.Advance(1);
      continue;
    }
    const torch::Tensor prediction = PredictionOf(f, scene, request.prediction);
    try {
      evaluator.Add(f, read(scene, t.scene, t.frame + 1).pose, prediction);
    } catch (const ShapeError& e) {
      throw DataError(scene.path() + ", frame group " + f.key + ": " + e.what());
    }
    bar.Advance(1);
  }
  bar.Finish();
  if (without_gt > 0)
    evaluator.Note(std::to_string(without_gt) + " frame(s) without ground-truth flow: skipped");
  if (evaluator.frames() == 0)
    throw DataError(request.folder + ": no frame with ground-truth flow to evaluate");
  EvalReport report = evaluator.Report();
  std::string metric_names;
  for (const MetricRequest& m : request.metrics)
    metric_names += (metric_names.empty() ? "" : ",") + m.name;
  report.context = {
      {"data", request.folder},
      {"prediction", request.prediction},
      {"frames_from",
       index_path.empty() ? "every frame with ground truth and a next frame" : index_path},
      {"metrics", metric_names}};
  return report;
}

}  // namespace teflow
