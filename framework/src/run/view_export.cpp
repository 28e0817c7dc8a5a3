// `teflow view`'s folder (teflow/run/view_export.hpp): per-frame binaries, the manifest, the page.
#include "teflow/run/view_export.hpp"

#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/data/categories.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/viz/flow_colors.hpp"

#ifndef TEFLOW_SOURCE_VIEWER_DIR
#define TEFLOW_SOURCE_VIEWER_DIR ""
#endif

namespace teflow {
namespace fs = std::filesystem;
namespace {

// The bytes of a contiguous CPU tensor of `dtype` (little-endian on every machine teflow builds
// on).
std::string Bytes(const torch::Tensor& t, torch::ScalarType dtype) {
  const torch::Tensor c = t.to(torch::kCPU, dtype).contiguous();
  return std::string(static_cast<const char*>(c.data_ptr()),
                     static_cast<std::size_t>(c.numel()) * c.element_size());
}

std::string ShapeText(const torch::Tensor& t) {
  std::string s = "[";
  for (int64_t d = 0; d < t.dim(); ++d) s += (d ? ", " : "") + std::to_string(t.size(d));
  return s + "]";
}

// One prediction source opened once: the folder's scene file, checked against the scene's frames.
struct OpenedPrediction {
  ViewPrediction spec;
  std::unique_ptr<H5Scene> file;  // null: the key is read from the scene's own frames
};

OpenedPrediction OpenPrediction(const ViewPrediction& p, const Scene& scene) {
  OpenedPrediction opened{p, nullptr};
  if (p.folder.empty()) return opened;
  const fs::path file = fs::path(p.folder) / (scene.name() + ".h5");
  if (!fs::exists(file)) {
    std::string there;
    if (fs::is_directory(p.folder)) {
      for (const auto& e : fs::directory_iterator(p.folder))
        if (e.path().extension() == ".h5") there += " " + e.path().filename().string();
    }
    throw DataError(
        "--pred " + p.name + "=" + p.folder + ": " + file.generic_string() +
        " does not exist; the viewed scene is " + scene.name() +
        (fs::is_directory(p.folder)
             ? "; the folder holds:" + (there.empty() ? std::string(" no .h5 files") : there)
             : "; the folder does not exist"));
  }
  opened.file = std::make_unique<H5Scene>(file.string());
  const std::vector<std::string> keys = FrameKeys(scene);
  if (opened.file->frame_keys() != keys) {
    throw DataError("--pred " + p.name + ": " + file.generic_string() + " has " +
                    std::to_string(opened.file->size()) + " frames (first " +
                    (opened.file->size() ? opened.file->FrameKey(0) : std::string("-")) +
                    "), the scene " + scene.name() + " has " + std::to_string(keys.size()) +
                    " (first " + (keys.empty() ? std::string("-") : keys.front()) +
                    "): the predictions are of other frames");
  }
  return opened;
}

// Prediction `p`'s absolute flow of frame `t` (undefined where that frame has none).
torch::Tensor PredictedFlow(const OpenedPrediction& p, const Frame& frame, int64_t t) {
  torch::Tensor flow;
  std::string where;
  if (p.file) {
    const Frame f = p.file->Read(t);
    auto it = f.extra.find(p.spec.key);
    if (it == f.extra.end()) return {};
    if (f.size() != frame.size()) {
      throw DataError("--pred " + p.spec.name + ": frame " + frame.key + " of " + p.file->path() +
                      " has " + std::to_string(f.size()) + " points, the scene's frame " +
                      std::to_string(frame.size()));
    }
    flow = it->second;
    where = p.file->path();
  } else {
    auto it = frame.extra.find(p.spec.key);
    if (it == frame.extra.end()) return {};
    flow = it->second;
    where = "the scene file";
  }
  if (flow.dim() != 2 || flow.size(0) != frame.size() || flow.size(1) != 3) {
    throw DataError("--pred " + p.spec.name + ": dataset " + p.spec.key + " of frame " + frame.key +
                    " in " + where + " has shape " + ShapeText(flow) + ", expected [" +
                    std::to_string(frame.size()) + ", 3] (absolute flow per point)");
  }
  return flow.to(torch::kFloat32);
}

std::string FileList(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string s = "{";
  for (std::size_t i = 0; i < files.size(); ++i)
    s += (i ? ", " : "") + JsonString(files[i].first) + ": " + JsonString(files[i].second);
  return s + "}";
}

// The page and three.js into `out`.
void CopyViewerFiles(const fs::path& out) {
  const fs::path dir = ViewerDir();
  const fs::path web = dir / "web", three = dir / "node_modules" / "three";
  const std::vector<std::pair<fs::path, fs::path>> copies = {
      {web / "index.html", out / "index.html"},
      {web / "viewer.js", out / "viewer.js"},
      {web / "viewer.css", out / "viewer.css"},
      {three / "build" / "three.module.js", out / "three" / "three.module.js"},
      {three / "build" / "three.core.js", out / "three" / "three.core.js"},
      {three / "examples" / "jsm" / "controls" / "OrbitControls.js",
       out / "three" / "OrbitControls.js"}};
  for (const auto& [from, to] : copies) {
    if (!fs::exists(from)) {
      throw ConfigError("the viewer's file " + from.generic_string() + " is missing" +
                        (from.string().find("node_modules") != std::string::npos
                             ? ": three.js is not installed; run ./setup.sh (it runs `npm ci` in "
                               "viewer/), or set TEFLOW_VIEWER_DIR to a viewer folder that has it"
                             : "; set TEFLOW_VIEWER_DIR to the source tree's viewer/ folder"));
    }
    fs::create_directories(to.parent_path());
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  }
}

int64_t FolderBytes(const fs::path& dir) {
  int64_t bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) bytes += static_cast<int64_t>(e.file_size());
  return bytes;
}

}  // namespace

std::string ViewerDir() {
  if (const char* env = std::getenv("TEFLOW_VIEWER_DIR"); env && *env) return env;
  return TEFLOW_SOURCE_VIEWER_DIR;
}

ViewSummary WriteViewFolder(const ViewRequest& request) {
  if (request.out.empty()) throw ConfigError("--out: a folder to write the viewer into is needed");
  DataSplit split = OpenDataSplit(request.data, request.split);
  const Scene* scene = nullptr;
  std::string names;
  for (const auto& s : split.scenes) {
    names += " " + s->name();
    if (request.scene.empty() || s->name() == request.scene || s->name() + ".h5" == request.scene) {
      scene = s.get();
      break;
    }
  }
  if (!scene) {
    throw DataError("--scene " + request.scene + ": not a scene of " + split.description +
                    "; its scenes:" + names);
  }
  const int64_t n = scene->size();
  const int64_t first = request.first_frame;
  const int64_t end = request.frames > 0 ? first + request.frames : n;
  if (first < 0 || first >= n || end > n) {
    throw ConfigError("--first-frame " + std::to_string(first) + " --frames " +
                      std::to_string(request.frames) + ": scene " + scene->name() +
                      " has frames 0.." + std::to_string(n - 1));
  }
  const bool is_h5 = split.source.rfind("kitti:", 0) != 0;
  if (request.votes && !is_h5) {
    throw ConfigError("--votes: " + split.source +
                      " is not a folder of .h5 scenes; supervise reads .h5 scenes (synth: and h5: "
                      "sources)");
  }

  std::vector<OpenedPrediction> predictions;
  for (const ViewPrediction& p : request.predictions)
    predictions.push_back(OpenPrediction(p, *scene));
  std::unique_ptr<LabelledScene> labelled;
  ViewSummary summary;
  summary.scene = scene->name();
  summary.source = split.description;
  summary.labels_from = "the scene's own datasets";
  std::string labels = request.labels;
  if (labels.empty() && !request.label_chain.empty()) {
    const std::string cached = LabelFolder(split, request.label_chain, request.data.cache_dir());
    if (fs::exists(fs::path(cached) / (scene->name() + ".h5"))) {
      labels = cached;
    } else {
      TEFLOW_LOG(kWarn) << "view: the experiment's labels are not in " << cached
                        << " yet (teflow label EXPERIMENT.yaml, or a run, writes them); showing "
                           "the scene's own";
    }
  }
  if (!labels.empty()) {
    labelled = std::make_unique<LabelledScene>(*scene, LoadSceneLabels(labels, *scene));
    summary.labels_from =
        "label sidecar " + (fs::path(labels) / (scene->name() + ".h5")).generic_string();
  }
  const Scene& source = labelled ? static_cast<const Scene&>(*labelled) : *scene;

  const fs::path out(request.out);
  fs::create_directories(out / "frames");
  CopyViewerFiles(out);
  summary.views.push_back("ground truth");
  for (const ViewPrediction& p : request.predictions) summary.views.push_back(p.name);

  std::ostringstream frames_json;
  ProgressBar progress("view: writing frames", static_cast<long>(end - first));
  Frame next = source.Read(first);
  torch::Tensor first_pose = next.pose;
  for (int64_t t = first; t < end; ++t) {
    const Frame f = std::move(next);
    const bool has_next = t + 1 < n;
    if (has_next) next = source.Read(t + 1);
    const std::string dir = "frames/" + std::to_string(t) + "/";
    fs::create_directories(out / dir);
    std::vector<std::pair<std::string, std::string>> files;
    auto write = [&](const std::string& what, const std::string& name, const std::string& bytes) {
      WriteFileAtomically((out / dir / name).string(), bytes);
      files.emplace_back(what, dir + name);
    };
    write("points", "points.f32", Bytes(f.points, torch::kFloat32));
    const torch::Tensor ego = has_next ? PoseFlow(f.points, f.pose, next.pose) : torch::Tensor();
    if (f.flow.defined() && has_next)
      write("flow", "flow.f32", Bytes(f.flow - ego, torch::kFloat32));
    for (std::size_t k = 0; k < predictions.size(); ++k) {
      const torch::Tensor flow = PredictedFlow(predictions[k], f, t);
      if (flow.defined() && has_next)
        write("pred" + std::to_string(k),
              "pred" + std::to_string(k) + ".f32",
              Bytes(flow - ego, torch::kFloat32));
    }
    if (f.ground_mask.defined()) write("ground", "ground.u8", Bytes(f.ground_mask, torch::kUInt8));
    if (f.flow_is_valid.defined())
      write("valid", "valid.u8", Bytes(f.flow_is_valid, torch::kUInt8));
    if (f.dynamic.defined()) write("dynamic", "dynamic.u8", Bytes(f.dynamic, torch::kUInt8));
    if (f.cluster.defined()) write("cluster", "cluster.i16", Bytes(f.cluster, torch::kInt16));
    if (f.instance_id.defined())
      write("instance", "instance.i16", Bytes(f.instance_id, torch::kInt16));
    if (f.flow_category.defined()) {
      const torch::Tensor category = f.flow_category.to(torch::kInt64).contiguous();
      torch::Tensor meta = torch::empty({f.size()}, torch::kUInt8);
      const int64_t* c = category.data_ptr<int64_t>();
      uint8_t* m = meta.data_ptr<uint8_t>();
      for (int64_t i = 0; i < f.size(); ++i) {
        const int mc = Av2MetaClass(static_cast<int>(c[i]));
        m[i] = static_cast<uint8_t>(mc < 0 ? 255 : mc);
      }
      write("class", "class.u8", Bytes(meta, torch::kUInt8));
    }
    if (request.votes && has_next && t >= request.supervise.history) {
      SuperviseRequest sup = request.supervise;
      sup.data = split.location;
      sup.scene = scene->name();
      sup.frame = t;
      sup.labels = labels;
      const SuperviseResult r = RunSupervise(sup);
      write("votes", "votes.json", SuperviseJson(sup, r));
      ++summary.vote_frames;
    }
    // The pose relative to the first shown frame: the page can hold the world still.
    const torch::Tensor rel = RelativePose(f.pose, first_pose).to(torch::kFloat64).contiguous();
    const double* m = rel.data_ptr<double>();
    std::string pose = "[";
    for (int64_t i = 0; i < 16; ++i) pose += (i ? ", " : "") + ShortestDouble(m[i]);
    pose += "]";
    frames_json << (t > first ? ",\n    " : "\n    ") << "{\"index\": " << t
                << ", \"key\": " << JsonString(f.key) << ", \"points\": " << f.size()
                << ", \"pose\": " << pose << ", \"files\": " << FileList(files) << "}";
    summary.max_points = std::max(summary.max_points, f.size());
    ++summary.frames;
    progress.Advance();
  }
  progress.Finish();

  std::ostringstream m;
  m << "{\n  \"format\": 1,\n  \"scene\": " << JsonString(scene->name())
    << ",\n  \"source\": " << JsonString(split.description)
    << ",\n  \"labels\": " << JsonString(summary.labels_from) << ",\n  \"views\": [";
  m << "{\"name\": \"ground truth\", \"flow\": \"flow\"}";
  for (std::size_t k = 0; k < request.predictions.size(); ++k) {
    const ViewPrediction& p = request.predictions[k];
    m << ", {\"name\": " << JsonString(p.name) << ", \"flow\": \"pred" << k << "\", \"from\": "
      << JsonString(p.folder.empty() ? "dataset " + p.key + " of the scene"
                                     : p.folder + " (" + p.key + ")")
      << "}";
  }
  m << "],\n  \"max_flow\": " << ShortestDouble(request.max_flow)
    << ",\n  \"max_error\": " << ShortestDouble(request.max_error) << ",\n  \"classes\": [";
  for (int c = 0; c < kMetaClassCount; ++c)
    m << (c ? ", " : "") << JsonString(MetaClassKeys()[static_cast<std::size_t>(c)]);
  m << "],\n  \"wheel\": [";
  const auto& wheel = FlowWheelColors();
  for (std::size_t i = 0; i < wheel.size(); ++i)
    m << (i ? ", " : "") << "[" << ShortestDouble(wheel[i][0]) << ", "
      << ShortestDouble(wheel[i][1]) << ", " << ShortestDouble(wheel[i][2]) << "]";
  m << "],\n  \"frames\": [" << frames_json.str() << "\n  ]\n}\n";
  WriteFileAtomically((out / "manifest.json").string(), m.str());
  summary.bytes = FolderBytes(out);
  return summary;
}

}  // namespace teflow
