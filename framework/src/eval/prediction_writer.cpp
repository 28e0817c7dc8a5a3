#include "prediction_writer.hpp"

#include <filesystem>

#include "teflow/data/h5_scene.hpp"

namespace teflow {

namespace fs = std::filesystem;

PredictionWriter::PredictionWriter(std::string dir) : dir_(std::move(dir)) {
  if (enabled()) fs::create_directories(dir_);
}

Frame PredictionWriter::FrameAt(const Scene& scene, int64_t t) {
  if (!enabled()) return scene.Read(t);
  if (&scene != held_) {
    Flush();
    held_ = &scene;
    for (int64_t i = 0; i < scene.size(); ++i) frames_.push_back(scene.Read(i));
  }
  return frames_.at(static_cast<std::size_t>(t));
}

void PredictionWriter::Record(const Scene& scene,
                              int64_t t,
                              const torch::Tensor& prediction,
                              bool scored) {
  if (!enabled() || !prediction.defined()) return;
  Frame& frame = frames_.at(static_cast<std::size_t>(t));
  frame.extra["prediction"] = prediction;
  if (scored) index_.push_back({scene.name(), frame.key});
}

void PredictionWriter::Flush() {
  if (!enabled() || held_ == nullptr) return;
  WriteH5Scene((fs::path(dir_) / (held_->name() + ".h5")).string(), frames_);
  frames_.clear();
}

void PredictionWriter::Finish() {
  if (!enabled()) return;
  Flush();
  held_ = nullptr;
  WriteIndexPkl((fs::path(dir_) / "index_eval.pkl").string(), index_);
}

}  // namespace teflow
