#include "teflow/run/data_stage.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/kitti.hpp"
#include "teflow/data/synth.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Bump when the generator's output changes, so old caches are not reused.
constexpr int kSynthGeneratorVersion = 1;

std::string CacheKey(const SynthPreset& p, const DataSection& d) {
  std::ostringstream s;
  s << kSynthGeneratorVersion << '|' << p.name << '|' << d.seed() << '|' << d.frames_per_scene();
  for (const SynthLidar& l : p.lidars) {
    s << '|' << l.azimuth_steps << ':' << l.mount_z;
    for (double e : l.elevations_deg) s << ',' << e;
  }
  s << '|' << p.range_noise << '|' << p.dropout << '|' << p.cars << p.pedestrians << p.parked;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016zx", std::hash<std::string>{}(s.str()));
  return std::string(hex).substr(0, 10);
}

DataSplit OpenSynth(const DataSection& d, const std::string& preset_name, const std::string& split) {
  const SynthPreset preset = SynthPresetNamed(preset_name);
  const fs::path folder = fs::path(d.cache_dir()) / ("synth-" + preset_name + "-" + CacheKey(preset, d)) / split;
  fs::create_directories(folder);
  const int64_t val_first = d.val_first_scene() < 0 ? d.train_scenes() : d.val_first_scene();
  const int64_t first = split == "train" ? 0 : val_first;
  const int64_t count = split == "train" ? d.train_scenes() : d.val_scenes();
  DataSplit out;
  out.location = folder.string();
  std::vector<int64_t> missing;
  for (int64_t i = first; i < first + count; ++i) {
    const fs::path file = folder / ("scene-" + std::to_string(i) + ".h5");
    if (!fs::exists(file)) missing.push_back(i);
  }
  if (!missing.empty()) {
    TEFLOW_LOG(kInfo) << "data: generating " << missing.size() << " synthetic " << split << " scene(s) of preset "
                      << preset_name << " into " << folder.string();
    ProgressBar bar("synth " + preset_name + " " + split, static_cast<long>(missing.size()));
    for (int64_t i : missing) {
      std::vector<Frame> frames = GenerateSynthScene(preset, static_cast<std::uint64_t>(d.seed()), static_cast<int>(i),
                                                     static_cast<int>(d.frames_per_scene()));
      WriteH5Scene((folder / ("scene-" + std::to_string(i) + ".h5")).string(), frames);  // atomic
      bar.Advance(1);
    }
    bar.Finish();
    out.generated = static_cast<int64_t>(missing.size());
  }
  for (int64_t i = first; i < first + count; ++i)
    out.scenes.push_back(std::make_unique<H5Scene>((folder / ("scene-" + std::to_string(i) + ".h5")).string()));
  out.description = "synth:" + preset_name + " " + split + ": " + std::to_string(count) + " scenes x " +
                    std::to_string(d.frames_per_scene()) + " frames" +
                    (out.generated ? " (" + std::to_string(out.generated) + " generated)" : " (cached)");
  return out;
}

DataSplit OpenH5Folder(const std::string& folder, const std::string& split) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw DataError("data.source h5:" + folder + ": no such folder");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().extension() == ".h5") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw DataError("data.source h5:" + folder + ": the folder has no .h5 scene files");
  DataSplit out;
  out.location = folder;
  int64_t frames = 0;
  for (const std::string& f : files) {
    out.scenes.push_back(std::make_unique<H5Scene>(f));
    frames += out.scenes.back()->size();
  }
  out.description = "h5:" + folder + " " + split + ": " + std::to_string(files.size()) + " scenes, " +
                    std::to_string(frames) + " frames";
  return out;
}

}  // namespace

DataSplit OpenDataSplit(const DataSection& data, const std::string& split) {
  if (split != "train" && split != "val") throw ConfigError("data split '" + split + "': use train or val");
  const std::string& source = data.source();
  const std::size_t colon = source.find(':');
  const std::string kind = source.substr(0, colon), rest = source.substr(colon + 1);
  DataSplit out;
  if (kind == "synth") {
    out = OpenSynth(data, rest, split);
  } else if (kind == "h5") {
    out = OpenH5Folder(rest, split);
  } else if (kind == "kitti") {
    out.location = rest;
    out.scenes.push_back(std::make_unique<KittiSequence>(rest));
    out.description = "kitti:" + rest + " " + split + ": 1 sequence, " + std::to_string(out.scenes[0]->size()) + " frames";
  } else {
    throw ConfigError("data.source '" + source + "': use synth:<preset>, h5:<folder> or kitti:<folder>");
  }
  out.source = source;
  return out;
}

}  // namespace teflow
