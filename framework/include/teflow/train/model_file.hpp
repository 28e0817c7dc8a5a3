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
// written before the record existed have no such key: ReadModelRecord says so and the caller asks
// for the experiment that trained them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"

namespace torch::nn {
class Module;
}
namespace torch::serialize {
class OutputArchive;
}

namespace teflow {

struct TEFLOW_API ModelRecord {
  std::string name;              ///< backbone plugin name
  ConfigNode options;            ///< its resolved options (a map)
  int64_t window_history = -1;   ///< -1 = not recorded
  /// The YAML text stored in the file (the keys above, in that order).
  std::string ToYaml() const;
};

/// Saves `archive` to `path` through a temporary file and a rename, so a crash never leaves a
/// half-written file under the final name.
TEFLOW_API void SaveArchiveAtomically(torch::serialize::OutputArchive& archive, const std::string& path);

/// Writes `model`'s parameters and buffers and, when `record` has a name, the record (atomically).
TEFLOW_API void SaveModelFile(const torch::nn::Module& model, const ModelRecord& record, const std::string& path);

/// The record of a model file; std::nullopt when the file has none (written before it was
/// recorded). Throws DataError naming the file when it does not exist, is not a LibTorch archive,
/// or holds a record that does not parse.
TEFLOW_API std::optional<ModelRecord> ReadModelRecord(const std::string& path);

/// Loads a model file's parameters and buffers into `model`. Throws DataError naming the file and
/// `what` (e.g. "backbone/deltaflow with the recorded options") when it does not exist, lacks a
/// tensor of the module, or holds one of another shape (another backbone, other options; LibTorch's
/// own load would silently take that shape).
TEFLOW_API void LoadModelWeights(torch::nn::Module& model, const std::string& path, const std::string& what);

}  // namespace teflow
