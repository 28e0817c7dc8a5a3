// teflow/src/eval/prediction_writer.hpp (internal) — writes an evaluation's predictions in the
// h5 layout: DIR/<scene>.h5 holds every frame of each evaluated scene, with `prediction` [N, 3]
// float32 (absolute flow, m/frame) on the frames that were predicted, and DIR/index_eval.pkl lists
// the scored frames (OpenSceneFlow's index of evaluated frames). Frames must arrive scene by scene:
// a scene is read into memory when its first frame is asked for and written when the next scene
// starts (or at Finish).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/data/index_files.hpp"
#include "teflow/data/scene.hpp"

namespace teflow {

class PredictionWriter {
 public:
  /// `dir` empty: writes nothing, and Frame reads from the scene directly.
  explicit PredictionWriter(std::string dir);

  bool enabled() const { return !dir_.empty(); }

  /// Frame t of `scene`; when writing, from the scene held in memory (which it loads, writing the
  /// previous scene, when `scene` is not the one held).
  Frame FrameAt(const Scene& scene, int64_t t);

  /// Stores `prediction` on frame t of the scene held (FrameAt was called for it); `scored` frames
  /// go into the index. Nothing when not writing.
  void Record(const Scene& scene, int64_t t, const torch::Tensor& prediction, bool scored);

  /// Writes the scene held and the index.
  void Finish();

 private:
  void Flush();

  std::string dir_;
  const Scene* held_ = nullptr;
  std::vector<Frame> frames_;
  std::vector<IndexEntry> index_;
};

}  // namespace teflow
