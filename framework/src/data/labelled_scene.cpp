#include "teflow/data/labelled_scene.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

void AttachFrameLabels(Frame& frame, const std::map<std::string, torch::Tensor>& labels) {
  if (labels.count("dufo")) frame.dynamic = labels.at("dufo").to(torch::kBool);
  if (labels.count("dufocluster")) frame.cluster = labels.at("dufocluster");
}

LabelledScene::LabelledScene(const Scene& scene, SceneLabels labels) : scene_(scene), labels_(std::move(labels)) {
  if (static_cast<int64_t>(labels_.frames.size()) != scene_.size()) {
    throw DataError("scene " + scene_.name() + ": " + std::to_string(labels_.frames.size()) + " labelled frames for " +
                    std::to_string(scene_.size()) + " frames; the label sidecar is stale, delete it to relabel");
  }
}

LabelledScene::~LabelledScene() = default;

Frame LabelledScene::Read(int64_t index) const {
  Frame f = scene_.Read(index);
  AttachFrameLabels(f, labels_.frames.at(static_cast<std::size_t>(index)));
  return f;
}

}  // namespace teflow
