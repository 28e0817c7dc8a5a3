#include "teflow/run/label_export.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/core/suggest.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/index_files.hpp"
#include "teflow/data/label_keys.hpp"
#include "teflow/run/label_stage.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Every frame's OpenSceneFlow labels in OpenSceneFlow's dtypes; the other keys are noted.
std::vector<std::map<std::string, torch::Tensor>> OpenSceneFlowLabels(
    const SceneLabels& labels, std::set<std::string>& written, std::set<std::string>& kept) {
  std::vector<std::map<std::string, torch::Tensor>> out(labels.frames.size());
  for (std::size_t i = 0; i < labels.frames.size(); ++i) {
    for (const auto& [key, value] : labels.frames[i]) {
      const OpenSceneFlowLabelKey* spec = FindOpenSceneFlowLabelKey(key);
      if (!spec) {
        kept.insert(key);
        continue;
      }
      out[i][key] = value.to(spec->dtype).contiguous();
      written.insert(key);
    }
  }
  return out;
}

// In place, every scene file and its folder must be writable; checked before anything is written.
void RequireWritableScenes(const DataSplit& split) {
  for (const auto& scene : split.scenes) {
    const auto* h5 = dynamic_cast<const H5Scene*>(scene.get());
    if (!h5) {
      throw DataError(split.location + ": scene " + scene->name() +
                      " is not an .h5 scene file, so there is no file to write its labels into; "
                      "use --into-copies DIR "
                      "to write it as a labelled OpenSceneFlow scene");
    }
    const fs::path file(h5->path());
    const std::string folder =
        file.has_parent_path() ? file.parent_path().string() : std::string(".");
    if (!IsWritable(folder)) {
      throw DataError(
          folder +
          ": the scene folder is read-only; --into-scenes writes the labels into its scene files "
          "(through a temporary file beside each). Make it writable, or use --into-copies DIR "
          "to write labelled copies elsewhere");
    }
    if (!IsWritable(file.string())) {
      throw DataError(file.string() +
                      ": the scene file is read-only; make it writable, or use --into-copies DIR");
    }
  }
}

// Index files of the copies: the source folder's own when it has them (a dataset's official
// evaluation frames), OpenSceneFlow's rule otherwise.
void WriteCopyIndex(const DataSplit& split, const fs::path& copies, LabelExportReport& report) {
  const fs::path source(split.location);
  const fs::path total = source / "index_total.pkl", eval = source / "index_eval.pkl";
  std::error_code ec;
  if (fs::is_directory(source, ec) && fs::exists(total, ec)) {
    for (const fs::path& f : {total, eval, source / "index_flow.pkl"}) {
      if (!fs::exists(f, ec)) continue;
      WriteIndexPkl((copies / f.filename()).string(), ReadIndexPkl(f.string()));  // checked, atomic
    }
    report.index = "index files copied from " + source.string();
    return;
  }
  const auto built_total = BuildIndexTotal(copies.string());
  const auto built_eval = BuildIndexEval(copies.string());
  WriteIndexPkl((copies / "index_total.pkl").string(), built_total);
  WriteIndexPkl((copies / "index_eval.pkl").string(), built_eval);
  report.index = "index_total.pkl (" + std::to_string(built_total.size()) +
                 " frames) and index_eval.pkl (" + std::to_string(built_eval.size()) +
                 " frames) built with OpenSceneFlow's rule";
  for (const std::string& line : IndexEvalShortfalls(copies.string(), built_eval))
    report.warnings.push_back(line);
}

}  // namespace

std::vector<std::string> SupportedSslLabels(const std::vector<std::string>& keys) {
  const auto has = [&](const char* k) {
    return std::find(keys.begin(), keys.end(), k) != keys.end();
  };
  std::vector<std::string> out;
  if (has("dufo") && has("dufocluster")) out.push_back("seflow_auto");
  if (has("dufo") && has("cluster") && has("nnd")) out.push_back("seflowpp_auto");
  return out;
}

LabelExportReport ExportLabelsToScenes(const DataSplit& split,
                                       const std::string& label_folder,
                                       const std::string& copies_dir) {
  LabelExportReport report;
  const bool in_place = copies_dir.empty();
  std::error_code ec;
  if (in_place) {
    if (split.source.rfind("synth:", 0) == 0) {
      throw DataError(
          "--into-scenes: data.source " + split.source +
          " reads its scenes from teflow's cache, which must not change; use --into-copies DIR, or "
          "write the "
          "scenes with `teflow synth --out DIR --index` and label --set data.source=h5:DIR");
    }
    RequireWritableScenes(split);
    report.folder = split.location;
  } else {
    fs::create_directories(copies_dir, ec);
    if (ec)
      throw DataError(copies_dir +
                      ": cannot create the folder for the labelled copies: " + ec.message());
    if (fs::equivalent(copies_dir, split.location, ec)) {
      throw DataError(
          copies_dir +
          ": this is the data's own folder; use --into-scenes to label the scenes in place");
    }
    if (!IsWritable(copies_dir))
      throw DataError(copies_dir + ": the folder for the labelled copies is read-only");
    report.folder = copies_dir;
  }
  std::set<std::string> written, kept;
  ProgressBar bar(in_place ? "labels into scenes" : "labelled copies",
                  static_cast<long>(split.scenes.size()));
  for (const auto& scene : split.scenes) {
    const SceneLabels labels = LoadSceneLabels(label_folder, *scene);
    const auto frames = OpenSceneFlowLabels(labels, written, kept);
    const std::vector<std::string> keys = FrameKeys(*scene);
    const auto* h5 = dynamic_cast<const H5Scene*>(scene.get());
    const std::string target =
        in_place ? h5->path() : (fs::path(copies_dir) / (scene->name() + ".h5")).string();
    if (h5) {
      WriteH5LabelsIntoScene(h5->path(), target, keys, frames);
    } else {  // e.g. a KITTI sequence: its frames in OpenSceneFlow's layout first, then the labels
      std::vector<Frame> all;
      for (int64_t i = 0; i < scene->size(); ++i) all.push_back(scene->Read(i));
      const bool has_ground = std::all_of(
          all.begin(), all.end(), [](const Frame& f) { return f.ground_mask.defined(); });
      if (!has_ground) {
        report.warnings.push_back(
            scene->name() + ": its frames have no ground_mask (e.g. KITTI carries none), which " +
            "OpenSceneFlow's HDF5Dataset reads for every frame: add one to the copies before " +
            "training OpenSceneFlow on them");
      }
      const std::string unlabelled = target + ".unlabelled";
      WriteH5Scene(unlabelled, all);
      try {
        WriteH5LabelsIntoScene(unlabelled, target, keys, frames);
      } catch (...) {
        fs::remove(unlabelled, ec);
        throw;
      }
      fs::remove(unlabelled, ec);
    }
    ++report.scenes;
    report.frames += scene->size();
    bar.Advance(1);
  }
  bar.Finish();
  for (const OpenSceneFlowLabelKey& k : OpenSceneFlowLabelKeys())
    if (written.count(k.key)) report.keys.push_back(k.key);
  report.kept_in_sidecar.assign(kept.begin(), kept.end());
  report.ssl_labels = SupportedSslLabels(report.keys);
  if (!in_place) {
    WriteCopyIndex(split, fs::path(copies_dir), report);
  } else if (!fs::exists(fs::path(split.location) / "index_total.pkl", ec)) {
    report.index =
        "no index_total.pkl in " + split.location + " (OpenSceneFlow's HDF5Dataset needs it)";
    report.warnings.push_back(
        split.location +
        ": no index_total.pkl; OpenSceneFlow's HDF5Dataset opens it first (teflow synth --index "
        "writes it for synthetic scenes; --into-copies DIR builds it)");
  } else {
    report.index = "index files of " + split.location + " left as they are";
  }
  if (report.ssl_labels.empty()) {
    report.warnings.push_back(
        "the written labels (" +
        (report.keys.empty() ? std::string("none") : JoinNames(report.keys)) +
        ") serve no OpenSceneFlow ssl_label: seflow_auto needs dufo and dufocluster, seflowpp_auto "
        "dufo, cluster and nnd");
  }
  return report;
}

}  // namespace teflow
