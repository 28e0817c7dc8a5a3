// teflow/train/model_file.hpp — a trained backbone on disk (best.pt, model.pt).
//
// The file is a LibTorch archive: the module's parameters and buffers (torch::nn::Module::save, so
// any LibTorch program loads it into the same module) and, under the key "teflow_model", a YAML
// string recording what the module is:
//
//   name: deltaflow                 # the backbone plugin
//   options: {num_frames: 5, ...}   # its resolved options (every default written out)
//   window_history: 3               # past frames of the windows it was trained and validated on
//
// so that `teflow predict` and `teflow supervise` rebuild the backbone from the file alone. Files
// written before the record existed have no such key: ModelFile::record() says so and the caller
// asks for the experiment that trained them.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"

namespace torch::nn {
class Module;
}
namespace torch::serialize {
class InputArchive;
class OutputArchive;
}  // namespace torch::serialize

namespace teflow {

struct TEFLOW_API ModelRecord {
  std::string name;             ///< backbone plugin name
  ConfigNode options;           ///< its resolved options (a map)
  int64_t window_history = -1;  ///< -1 = not recorded
  /// The YAML text stored in the file (the keys above, in that order).
  std::string ToYaml() const;
};

/// Saves `archive` to `path` through a temporary file and a rename, so a crash never leaves a
/// half-written file under the final name.
TEFLOW_API void SaveArchiveAtomically(torch::serialize::OutputArchive& archive,
                                      const std::string& path);

/// Writes `model`'s parameters and buffers and, when `record` has a name, the record (atomically).
TEFLOW_API void SaveModelFile(const torch::nn::Module& model,
                              const ModelRecord& record,
                              const std::string& path);

/// A model file opened once: its record and its weights, read from the same archive.
class TEFLOW_API ModelFile {
 public:
  /// Throws DataError naming the file when it does not exist, is not a LibTorch archive, or holds a
  /// record that does not parse.
  explicit ModelFile(const std::string& path);
  ~ModelFile();
  ModelFile(const ModelFile&) = delete;
  ModelFile& operator=(const ModelFile&) = delete;

  const std::string& path() const { return path_; }
  /// std::nullopt when the file has no record (written before it was recorded).
  const std::optional<ModelRecord>& record() const { return record_; }

  /// Loads the parameters and buffers into `model`. Throws DataError naming the file and `what`
  /// (e.g. "backbone/deltaflow with the recorded options") when it lacks a tensor of the module or
  /// holds one of another shape (another backbone, other options; LibTorch's own load would
  /// silently take that shape).
  void LoadWeightsInto(torch::nn::Module& model, const std::string& what) const;

 private:
  std::string path_;
  std::unique_ptr<torch::serialize::InputArchive> archive_;
  std::optional<ModelRecord> record_;
};

}  // namespace teflow
