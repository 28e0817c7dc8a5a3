#include "teflow/train/model_file.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <sstream>
#include <utility>
#include <vector>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

constexpr const char* kRecordKey = "teflow_model";

torch::serialize::InputArchive OpenArchive(const std::string& path) {
  if (!fs::exists(path)) throw DataError(path + ": no such model file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw DataError(path + ": not a LibTorch model file (best.pt or model.pt of a teflow run): " +
                    e.what_without_backtrace());
  }
  return archive;
}

}  // namespace

std::string ModelRecord::ToYaml() const {
  ConfigNode root = ConfigNode::Map();
  root.Set("name", ConfigNode::Scalar(name));
  root.Set("options", options.IsNull() ? ConfigNode::Map() : options);
  root.Set("window_history", ConfigNode::Scalar(std::to_string(window_history)));
  return root.ToYaml();
}

void SaveArchiveAtomically(torch::serialize::OutputArchive& archive, const std::string& path) {
  // Serialised in memory first: LibTorch's file writer throws from its destructor when the disk
  // fills (std::terminate); a string stream cannot fail, and AtomicWrite reports a full disk.
  std::ostringstream bytes;
  archive.save_to(bytes);
  WriteFileAtomically(path, bytes.str());
}

void SaveModelFile(const torch::nn::Module& model,
                   const ModelRecord& record,
                   const std::string& path) {
  torch::serialize::OutputArchive archive;
  model.save(archive);
  if (!record.name.empty()) archive.write(kRecordKey, c10::IValue(record.ToYaml()));
  SaveArchiveAtomically(archive, path);
}

ModelFile::ModelFile(const std::string& path)
    : path_(path), archive_(std::make_unique<torch::serialize::InputArchive>(OpenArchive(path))) {
  c10::IValue stored;
  if (!archive_->try_read(kRecordKey, stored) || !stored.isString()) return;
  ModelRecord record;
  try {
    const ConfigNode root = ParseYaml(stored.toStringRef(), path + " (" + kRecordKey + ")");
    record.name = root.At("name").AsString();
    if (const ConfigNode* options = root.Find("options")) record.options = *options;
    if (const ConfigNode* history = root.Find("window_history"))
      record.window_history = history->AsInt();
  } catch (const ConfigError& e) {
    throw DataError(path + ": its model record does not parse: " + e.what());
  }
  record_ = std::move(record);
}

ModelFile::~ModelFile() = default;

void ModelFile::LoadWeightsInto(torch::nn::Module& model, const std::string& what) const {
  const std::string mismatch =
      path_ + ": its tensors do not fit " + what + " (another backbone or other options?): ";
  // LibTorch's load replaces each tensor whatever its shape, so the shapes are compared here.
  std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
  for (const auto& p : model.named_parameters())
    shapes.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : model.named_buffers()) shapes.emplace_back(b.key(), b.value().sizes().vec());
  try {
    model.load(*archive_);
  } catch (const c10::Error& e) {
    throw DataError(mismatch + e.what_without_backtrace());
  }
  std::size_t i = 0;
  const auto check = [&](const std::string& key, const torch::Tensor& t) {
    const auto& [name, before] = shapes.at(i++);
    if (name != key || t.sizes().vec() != before) {
      throw DataError(mismatch + name + " is " + c10::str(t.sizes()) + " in the file, " +
                      c10::str(c10::IntArrayRef(before)) + " in the module");
    }
  };
  for (const auto& p : model.named_parameters()) check(p.key(), p.value());
  for (const auto& b : model.named_buffers()) check(b.key(), b.value());
}

}  // namespace teflow
