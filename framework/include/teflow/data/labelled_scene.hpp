// teflow/data/labelled_scene.hpp — a scene whose frames come with the label stage's labels: reads
// frame i from the wrapped scene and attaches its `dufo` (Frame::dynamic) and `dufocluster`
// (Frame::cluster) labels, so the window builder copies them into windows.
#pragma once

#include <torch/types.h>

#include <map>
#include <string>

#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"
#include "teflow/data/scene_labels.hpp"

namespace teflow {

/// Sets `frame.dynamic` from `labels["dufo"]` and `frame.cluster` from `labels["dufocluster"]`
/// when present (one frame's entry of SceneLabels) — or, when the chain made SeFlow++'s labels,
/// both from `labels["seflowpp_auto"]` (dynamic = label > 0, cluster = label; OpenSceneFlow's
/// ssl_label=seflowpp_auto) — and puts every flow-like label ([N, 3]
/// float32, e.g. segmenter/teacher_flow's teacher) into `frame.extra` under its key, where a
/// supervisor's stored_flow finds it.
TEFLOW_API void AttachFrameLabels(Frame& frame, const std::map<std::string, torch::Tensor>& labels);

class TEFLOW_API LabelledScene final : public Scene {
 public:
  /// `scene` must outlive this object; `labels` has one entry per frame (DataError otherwise).
  LabelledScene(const Scene& scene, SceneLabels labels);
  ~LabelledScene() override;
  std::string name() const override { return scene_.name(); }
  int64_t size() const override { return scene_.size(); }
  Frame Read(int64_t index) const override;
  std::string FrameKey(int64_t index) const override { return scene_.FrameKey(index); }

 private:
  const Scene& scene_;
  SceneLabels labels_;
};

}  // namespace teflow
