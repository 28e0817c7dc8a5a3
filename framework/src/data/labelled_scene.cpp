#include "teflow/data/labelled_scene.hpp"

#include <torch/torch.h>

#include "teflow/core/error.hpp"

namespace teflow {

void AttachFrameLabels(Frame& frame, const std::map<std::string, torch::Tensor>& labels) {
  if (const auto seflowpp = labels.find("seflowpp_auto"); seflowpp != labels.end()) {
    // SeFlow++'s labels (segmenter/seflowpp_auto): dynamic = in a dynamic cluster, the cluster its
    // id.
    frame.dynamic = seflowpp->second > 0;
    frame.cluster = seflowpp->second;
  } else {
    if (labels.count("dufo")) frame.dynamic = labels.at("dufo").to(torch::kBool);
    if (labels.count("dufocluster")) frame.cluster = labels.at("dufocluster");
  }
  // A flow-like label ([N, 3] float32, e.g. segmenter/teacher_flow's) is a dataset of the frame.
  for (const auto& [key, value] : labels) {
    if (value.dim() == 2 && value.size(0) == frame.size() && value.size(1) == 3 &&
        value.scalar_type() == torch::kFloat32)
      frame.extra[key] = value;
  }
}

LabelledScene::LabelledScene(const Scene& scene, SceneLabels labels)
    : scene_(scene), labels_(std::move(labels)) {
  if (static_cast<int64_t>(labels_.frames.size()) != scene_.size()) {
    throw DataError("scene " + scene_.name() + ": " + std::to_string(labels_.frames.size()) +
                    " labelled frames for " + std::to_string(scene_.size()) +
                    " frames; the label sidecar is stale, delete it to relabel");
  }
}

LabelledScene::~LabelledScene() = default;

Frame LabelledScene::Read(int64_t index) const {
  Frame f = scene_.Read(index);
  AttachFrameLabels(f, labels_.frames.at(static_cast<std::size_t>(index)));
  return f;
}

}  // namespace teflow
