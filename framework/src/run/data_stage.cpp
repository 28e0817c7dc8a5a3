#include "teflow/run/data_stage.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/kitti.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/eval/evaluate_backbone.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Bump when the generator's output changes, so old caches are not reused.
constexpr int kSynthGeneratorVersion = 3;  // 2: the measured street, 3: its class mix (issue 41)

std::string CacheKey(const SynthPreset& p, const DataSection& d) {
  std::ostringstream s;
  s << kSynthGeneratorVersion << '|' << p.name << '|' << d.seed() << '|' << d.frames_per_scene();
  for (const SynthLidar& l : p.lidars) {
    s << '|' << l.azimuth_steps << ':' << l.mount_z;
    for (double e : l.elevations_deg) s << ',' << e;
  }
  s << '|' << p.range_noise << '|' << p.dropout << '|' << p.grazing_cos << ',' << p.falloff_range
    << '|' << p.cars << p.pedestrians << ',' << p.cyclists << '|' << p.trucks << p.buses
    << p.articulated << '|' << p.parked_share << p.stopped_share << p.slow_share << p.standing_share
    << '|' << p.max_range;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016zx", std::hash<std::string>{}(s.str()));
  return std::string(hex).substr(0, 10);
}

DataSplit OpenSynth(const DataSection& d,
                    const std::string& preset_name,
                    const std::string& split) {
  const SynthPreset preset = SynthPresetNamed(preset_name);
  const fs::path folder =
      fs::path(d.cache_dir()) / ("synth-" + preset_name + "-" + CacheKey(preset, d)) / split;
  fs::create_directories(folder);
  const int64_t val_first = d.val_first_scene() < 0 ? d.train_scenes() : d.val_first_scene();
  const int64_t first = split == "train" ? 0
                        : split == "val" ? val_first
                                         : val_first + d.val_scenes();
  const int64_t count = split == "train" ? d.train_scenes()
                        : split == "val" ? d.val_scenes()
                                         : d.select_scenes();
  DataSplit out;
  out.location = folder.string();
  const auto scene_file = [&](int64_t i) {
    return (folder / ("scene-" + std::to_string(i) + ".h5")).string();
  };
  // The cached scenes, each opened once; one that does not open (truncated) is ours to remake (a
  // user's own data file is never touched: an error there).
  std::vector<std::unique_ptr<H5Scene>> opened(static_cast<std::size_t>(count));
  std::vector<int64_t> missing;
  for (int64_t i = first; i < first + count; ++i) {
    if (fs::exists(scene_file(i))) {
      try {
        opened[static_cast<std::size_t>(i - first)] = std::make_unique<H5Scene>(scene_file(i));
        continue;
      } catch (const DataError& e) {
        TEFLOW_LOG(kWarn) << "data: cached scene " << e.what() << "; generating it again";
      }
    }
    missing.push_back(i);
  }
  if (!missing.empty()) {
    TEFLOW_LOG(kInfo) << "data: generating " << missing.size() << " synthetic " << split
                      << " scene(s) of preset " << preset_name << " into " << folder.string();
    ProgressBar bar("synth " + preset_name + " " + split, static_cast<long>(missing.size()));
    for (int64_t i : missing) {
      ThrowIfStopRequested("data: synth " + preset_name + " " + split,
                           "the scenes written so far are kept; run again (or --resume) to go on");
      WriteH5Scene(scene_file(i),  // atomic
                   GenerateSynthScene(preset,
                                      static_cast<std::uint64_t>(d.seed()),
                                      static_cast<int>(i),
                                      static_cast<int>(d.frames_per_scene())));
      opened[static_cast<std::size_t>(i - first)] = std::make_unique<H5Scene>(scene_file(i));
      bar.Advance(1);
    }
    bar.Finish();
    out.generated = static_cast<int64_t>(missing.size());
  }
  for (auto& scene : opened) out.scenes.push_back(std::move(scene));
  out.description =
      "synth:" + preset_name + " " + split + ": " + std::to_string(count) + " scenes x " +
      std::to_string(d.frames_per_scene()) + " frames" +
      (out.generated ? " (" + std::to_string(out.generated) + " generated)" : " (cached)");
  return out;
}

// The entries of `index` (an index_eval.pkl) as (scene, frame) positions in `out.scenes`.
void ReadEvalIndex(const std::string& index, DataSplit& out) {
  std::map<std::string, std::size_t> scene_of;
  for (std::size_t i = 0; i < out.scenes.size(); ++i) scene_of[out.scenes[i]->name()] = i;
  std::map<std::size_t, std::map<std::string, int64_t>> frame_of;  // filled per scene on first use
  const std::vector<IndexEntry> entries = ReadIndexPkl(index);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const IndexEntry& e = entries[k];
    const auto scene = scene_of.find(e.scene);
    if (scene == scene_of.end()) {
      std::vector<std::string> names;
      for (const auto& [name, i] : scene_of) names.push_back(name);
      throw DataError(index + ": entry " + std::to_string(k) + " [" + e.scene + ", " + e.timestamp +
                      "]: no scene " + e.scene + ".h5 in " + out.location +
                      DidYouMean(e.scene, names) + " (the folder has " +
                      std::to_string(names.size()) + " scenes)");
    }
    auto& frames = frame_of[scene->second];
    if (frames.empty()) {
      const std::vector<std::string> keys = FrameKeys(*out.scenes[scene->second]);
      for (std::size_t t = 0; t < keys.size(); ++t) frames[keys[t]] = static_cast<int64_t>(t);
    }
    const auto frame = frames.find(e.timestamp);
    if (frame == frames.end()) {
      const Scene& s = *out.scenes[scene->second];
      throw DataError(index + ": entry " + std::to_string(k) + " [" + e.scene + ", " + e.timestamp +
                      "]: scene " + e.scene + " has no frame group " + e.timestamp + " (its " +
                      std::to_string(s.size()) + " frames are " + s.FrameKey(0) + " ... " +
                      s.FrameKey(s.size() - 1) + ")");
    }
    out.eval_frames.emplace_back(scene->second, frame->second);
  }
  out.eval_index = index;
}

DataSplit OpenH5Folder(const std::string& folder,
                       const std::string& split,
                       const std::string& key) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw DataError(key + " h5:" + folder + ": no such folder");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().extension() == ".h5") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw DataError(key + " h5:" + folder + ": the folder has no .h5 scene files");
  DataSplit out;
  out.location = folder;
  int64_t frames = 0;
  for (const std::string& f : files) {
    out.scenes.push_back(std::make_unique<H5Scene>(f));
    frames += out.scenes.back()->size();
  }
  out.description = "h5:" + folder + " " + split + ": " + std::to_string(files.size()) +
                    " scenes, " + std::to_string(frames) + " frames";
  return out;
}

// h5:<root>: OpenSceneFlow's <root>/train and <root>/val when either is there, else the folder
// itself.
DataSplit OpenH5Source(const std::string& root, const std::string& split, const std::string& key) {
  std::error_code ec;
  const bool layout = fs::is_directory(fs::path(root) / "train", ec) ||
                      fs::is_directory(fs::path(root) / "val", ec);
  if (!layout) return OpenH5Folder(root, split, key);
  const fs::path folder = fs::path(root) / split;
  if (!fs::is_directory(folder, ec)) {
    throw DataError(key + " h5:" + root + ": an OpenSceneFlow dataset root (it has " +
                    (split == "val" ? "train/" : "val/") + ") without " + split + "/, the " +
                    split + " split's folder; expected " +
                    (fs::path(root) / "train").generic_string() + " and " +
                    (fs::path(root) / "val").generic_string() +
                    ", each with .h5 scenes and index_total.pkl" + " (val: and index_eval.pkl)");
  }
  DataSplit out = OpenH5Folder(folder.string(), split, key);
  const fs::path index = folder / "index_eval.pkl";
  if (split == "val") {
    if (fs::exists(index)) {
      ReadEvalIndex(index.string(), out);
      out.description +=
          ", " + std::to_string(out.eval_frames.size()) + " eval frames (index_eval.pkl)";
    } else {
      TEFLOW_LOG(kWarn)
          << key << " h5:" << root << ": " << folder.generic_string()
          << " has no index_eval.pkl; every frame with a window is evaluated (OpenSceneFlow "
             "evaluates "
             "the index's frames only; `teflow synth --index` shows how one is built)";
    }
  }
  return out;
}

}  // namespace

DataSplit OpenDataSplit(const DataSection& data, const std::string& split) {
  if (split != "train" && split != "val" && split != "select")
    throw ConfigError("data split '" + split + "': use train, val or select");
  const std::string& own = split == "train" ? data.train()
                           : split == "val" ? data.val()
                                            : data.select();
  const std::string& source = own.empty() ? data.source() : own;
  if (split == "select" && own.empty() &&
      (source.rfind("synth:", 0) != 0 || data.select_scenes() < 1)) {
    throw ConfigError(
        "train.validation.split: select needs scenes of its own, apart from the scored val "
        "scenes: data.select_scenes >= 1 with synthetic data (now " +
        std::to_string(data.select_scenes()) + ", source '" + source +
        "'), or data.select: h5:<folder of .h5 scenes>; or choose best.pt on the scored val "
        "scenes with train.validation.split: val");
  }
  const std::string key = own.empty() ? "data.source" : "data." + split;  // named in every message
  const std::size_t colon = source.find(':');
  const std::string kind = source.substr(0, colon), rest = source.substr(colon + 1);
  DataSplit out;
  if (kind == "synth") {
    out = OpenSynth(data, rest, split);
  } else if (kind == "h5") {
    out = OpenH5Source(rest, split, key);
  } else if (kind == "kitti") {
    out.location = rest;
    out.scenes.push_back(std::make_unique<KittiSequence>(rest));
    out.description = "kitti:" + rest + " " + split + ": 1 sequence, " +
                      std::to_string(out.scenes[0]->size()) + " frames";
  } else {
    throw ConfigError(key + " '" + source + "': use synth:<preset>, h5:<folder> or kitti:<folder>");
  }
  out.source = source;
  return out;
}

std::vector<EvalFrame> SplitEvalFrames(const DataSplit& split,
                                       int64_t history,
                                       int64_t first_frame,
                                       int64_t max_frames,
                                       std::string* note) {
  std::vector<const Scene*> scenes;
  for (const auto& scene : split.scenes) scenes.push_back(scene.get());
  std::vector<EvalFrame> frames = EvalFrames(scenes, std::max(history, first_frame));
  if (!split.eval_index.empty()) {
    std::set<std::pair<const Scene*, int64_t>> listed;
    for (const auto& [scene, t] : split.eval_frames) listed.insert({scenes.at(scene), t});
    std::vector<EvalFrame> kept;
    for (const EvalFrame& f : frames)
      if (listed.count({f.scene, f.t})) kept.push_back(f);
    if (note && kept.size() < listed.size()) {
      *note = std::to_string(listed.size() - kept.size()) + " of the " +
              std::to_string(listed.size()) + " frames of " + split.eval_index +
              " have fewer than " + std::to_string(std::max(history, first_frame)) +
              " frames before them or none after: not evaluated";
    }
    frames = std::move(kept);
  }
  return SpreadEvenly(frames, max_frames);
}

}  // namespace teflow
