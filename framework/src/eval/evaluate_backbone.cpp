#include "teflow/eval/evaluate_backbone.hpp"

#include <torch/torch.h>

#include "teflow/core/progress.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {

EvalReport EvaluateBackbone(Backbone& backbone, const std::vector<const Scene*>& scenes, const WindowOptions& window,
                            const std::vector<MetricRequest>& metrics, const std::string& label) {
  Evaluator evaluator(metrics);
  long total = 0;
  for (const Scene* s : scenes) total += static_cast<long>(TargetFrames(s->size(), window.history()).size());
  ProgressBar bar("eval " + label, total);
  backbone.eval();
  torch::NoGradGuard no_grad;
  for (const Scene* scene : scenes) {
    for (int64_t t : TargetFrames(scene->size(), window.history())) {
      const Frame frame = scene->Read(t);
      bar.Advance(1);
      if (!frame.flow.defined()) {
        evaluator.Note(scene->name() + ": frames without ground-truth flow are not evaluated");
        continue;
      }
      const torch::Tensor next_pose = scene->Read(t + 1).pose;
      Batch batch;
      batch.windows.push_back(BuildWindow(*scene, t, window));
      const torch::Tensor residual = backbone.Forward(batch).front().to(torch::kCPU, torch::kFloat32);
      torch::Tensor prediction = PoseFlow(frame.points, frame.pose, next_pose).to(torch::kFloat32);
      prediction.index_add_(0, batch.windows.front().point_index, residual);
      evaluator.Add(frame, next_pose, prediction);
    }
  }
  bar.Finish();
  EvalReport report = evaluator.Report();
  report.context.push_back({"evaluated", label});
  return report;
}

}  // namespace teflow
