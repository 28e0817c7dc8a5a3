#include "teflow/run/supervise.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <sstream>

#include "teflow/api/backbone.hpp"
#include "teflow/api/window_needs.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/registry.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/labelled_scene.hpp"
#include "teflow/data/window_builder.hpp"
#include "teflow/losses/window_labels.hpp"
#include "teflow/run/label_stage.hpp"
#include "teflow/run/tool_defaults.hpp"
#include "teflow/train/model_file.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

std::string ChainText(const std::vector<PluginRef>& chain) {
  std::string out;
  for (const PluginRef& p : chain) out += (out.empty() ? "" : " + ") + p.name();
  return out;
}

std::string Vector(const std::array<double, 3>& v) {
  return "[" + JsonNumber(v[0]) + ", " + JsonNumber(v[1]) + ", " + JsonNumber(v[2]) + "]";
}

std::string Fixed(double v, int digits = 3) { return FixedDecimal(v, digits); }

double Norm(const std::array<double, 3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

}  // namespace

SuperviseResult RunSupervise(const SuperviseRequest& request) {
  fs::path file = fs::path(request.data) / request.scene;
  if (file.extension() != ".h5") file += ".h5";
  if (!fs::exists(file)) {
    throw DataError("--scene " + request.scene + ": " + file.generic_string() +
                    " does not exist (--data " + request.data +
                    " is a folder of OpenSceneFlow .h5 scenes)");
  }
  const H5Scene scene(file.string());
  if (request.frame < 0 || request.frame + 1 >= scene.size()) {
    throw DataError("--frame " + std::to_string(request.frame) + ": " + file.generic_string() +
                    " has frames 0.." + std::to_string(scene.size() - 1) +
                    "; a window needs t and t+1, so t in 0.." + std::to_string(scene.size() - 2));
  }
  const Registry& registry = Registry::Global();
  std::vector<ObjectivePart> parts = {
      {request.supervisor, request.supervisor_options, 1.0, "--supervisor"}};
  parts.insert(parts.end(), request.added.begin(), request.added.end());
  auto supervisor = CreateObjective(registry, parts);
  std::shared_ptr<Backbone>
      backbone;  // shapes the window (frames, range); predicts with a checkpoint
  std::string backbone_name = request.backbone;
  ConfigNode backbone_options = request.backbone_options;
  std::optional<ModelFile> model_file;
  if (!request.checkpoint.empty()) model_file.emplace(request.checkpoint);
  if (model_file && backbone_name.empty()) {
    // The model file's record (teflow/train/model_file.hpp) says what it is.
    const std::optional<ModelRecord>& record = model_file->record();
    if (!record) {
      throw ConfigError("--checkpoint " + request.checkpoint +
                        " records no backbone (written by an earlier teflow); give --backbone NAME "
                        "(the plugin it was "
                        "trained as) or --experiment");
    }
    backbone_name = record->name;
    backbone_options = record->options;
  }
  if (!backbone_name.empty())
    backbone = registry.Create<Backbone>(backbone_name, backbone_options, "--backbone");
  if (model_file) {
    model_file->LoadWeightsInto(*backbone, "backbone/" + backbone_name + " with these options");
    backbone->eval();
  }

  SuperviseResult result;
  result.scene = scene.name();
  result.frame = request.frame;
  result.frame_key = scene.FrameKey(request.frame);
  // Labels: the scene's own, or the chain's.
  std::unique_ptr<LabelledScene> labelled;
  const Scene* source = &scene;
  if (scene.Read(request.frame).dynamic.defined()) {
    result.labels_from = "the scene's dufo / dufocluster datasets";
  } else if (!request.labels.empty()) {
    labelled = std::make_unique<LabelledScene>(scene, LoadSceneLabels(request.labels, scene));
    source = labelled.get();
    result.labels_from =
        "label sidecar " + (fs::path(request.labels) / (scene.name() + ".h5")).generic_string();
  } else {
    const std::vector<PluginRef> chain =
        request.label_chain.empty() ? LoadToolDefaults().label_chain : request.label_chain;
    TEFLOW_LOG(kInfo) << "supervise: " << scene.name() << " has no dufo labels; labelling it with "
                      << ChainText(chain);
    labelled = std::make_unique<LabelledScene>(scene, LabelScene(scene, chain, request.threads));
    source = labelled.get();
    result.labels_from = "label chain " + ChainText(chain);
  }
  WindowOptions windows =
      WindowsFor(backbone ? backbone->Needs() : BackboneNeeds::ForFrames(request.history + 2),
                 supervisor->Needs());
  if (!request.range.empty()) windows.range(request.range);  // --range over the backbone's grid
  windows.history(std::max(windows.history(), request.history));
  Batch batch;
  batch.windows = {BuildWindow(*source, request.frame, windows)};
  const Window& w = batch.windows.front();
  result.points = w.points.size(0);
  result.dynamic_points = DynamicClusterMask(w).sum().item<int64_t>();
  for (const WindowFrame& f : w.frames) result.frame_offsets.push_back(f.offset);
  BackboneOutputs outputs;
  if (!request.checkpoint.empty()) {
    RequireExtraOutputs(*backbone, "backbone/" + backbone_name, supervisor->Needs(), "supervise");
    torch::NoGradGuard no_grad;
    outputs = backbone->ForwardWithExtras(batch);
    outputs.flow.front() = outputs.flow.front().to(torch::kCPU, torch::kFloat32);
    for (auto& [name, per_window] : outputs.extras) per_window.front() = per_window.front().cpu();
    result.prediction = "backbone/" + backbone_name + " from " + request.checkpoint;
  } else {
    if (!supervisor->Needs().extra_outputs.empty()) {
      throw ConfigError("supervise: the supervisor reads the backbone's extra outputs (" +
                        supervisor->Needs().extra_outputs.front() +
                        "), which only a trained backbone predicts: pass --checkpoint");
    }
    outputs.flow = {torch::zeros({result.points, 3})};
    result.prediction = "zero (the start of training)";
  }
  result.supervision = supervisor->InspectWithExtras(batch, outputs.flow, outputs.extras);
  return result;
}

std::string SuperviseJson(const SuperviseRequest& request, const SuperviseResult& r) {
  std::ostringstream js;
  js << "{\n  \"scene\": " << JsonString(r.scene) << ",\n  \"frame\": " << request.frame
     << ",\n  \"frame_key\": " << JsonString(r.frame_key)
     << ",\n  \"supervisor\": " << JsonString(request.supervisor)
     << ",\n  \"supervisor_options\": " << JsonString(request.supervisor_options.ToYaml())
     << ",\n  \"prediction\": " << JsonString(r.prediction)
     << ",\n  \"labels\": " << JsonString(r.labels_from)
     << ",\n  \"window\": {\"points\": " << r.points
     << ", \"dynamic_clustered_points\": " << r.dynamic_points << ", \"frames\": [";
  for (std::size_t i = 0; i < r.frame_offsets.size(); ++i)
    js << (i ? ", " : "") << r.frame_offsets[i];
  js << "]},\n  \"terms\": [";
  const auto& terms = r.supervision.terms;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    js << (i ? ", " : "") << "{\"name\": " << JsonString(terms[i].name)
       << ", \"value\": " << JsonNumber(terms[i].value.item<double>())
       << ", \"weight\": " << JsonNumber(terms[i].weight) << "}";
  }
  js << "],\n  \"total\": " << JsonNumber(TotalLoss(terms).item<double>())
     << ",\n  \"clusters\": [";
  const auto& clusters = r.supervision.clusters;
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    const ClusterSupervision& c = clusters[i];
    js << (i ? "," : "") << "\n    {\"window\": " << c.window << ", \"cluster\": " << c.cluster
       << ", \"points\": " << c.points << ", \"mean_prediction\": " << Vector(c.mean_prediction)
       << ", \"winner\": " << c.winner;
    if (c.winner >= 0)
      js << ", \"target\": " << Vector(c.target)
         << ", \"mean_error\": " << JsonNumber(c.mean_error);
    js << ", \"note\": " << JsonString(c.note) << ",\n     \"candidates\": [";
    for (std::size_t k = 0; k < c.candidates.size(); ++k) {
      const SupervisionCandidate& s = c.candidates[k];
      js << (k ? ",\n                    " : "") << "{\"flow\": " << Vector(s.flow)
         << ", \"source\": " << s.source << ", \"weight\": " << JsonNumber(s.weight)
         << ", \"score\": " << JsonNumber(s.score)
         << ", \"agrees_with_winner\": " << (s.agrees_with_winner ? "true" : "false") << "}";
    }
    js << "]}";
  }
  js << "\n  ]\n}\n";
  return js.str();
}

std::string SuperviseText(const SuperviseResult& r) {
  std::ostringstream out;
  out << r.scene << " frame " << r.frame << " (" << r.frame_key << "): " << r.points << " points, "
      << r.dynamic_points << " dynamic and clustered; frames";
  for (int o : r.frame_offsets) out << " " << (o > 0 ? "+" : "") << o;
  std::size_t width = 18;
  for (const LossTerm& t : r.supervision.terms) width = std::max(width, t.name.size() + 2);
  out << "\nlabels: " << r.labels_from << "\nprediction: " << r.prediction << "\n\n"
      << std::left << std::setw(static_cast<int>(width)) << "term" << std::setw(24) << "value"
      << "weight\n";
  for (const LossTerm& t : r.supervision.terms) {
    out << std::left << std::setw(static_cast<int>(width)) << t.name << std::setw(24)
        << ShortestDouble(t.value.item<double>()) << ShortestDouble(t.weight) << "\n";
  }
  if (r.supervision.clusters.empty()) {
    out << "\n(no cluster records: no dynamic cluster qualified, or this supervisor does not "
           "report them)\n";
    return out.str();
  }
  out << "\ncluster  points  pool  winner(source)  agreeing  target (m/frame)            |target|  "
         "mean |pred|  error\n";
  for (const ClusterSupervision& c : r.supervision.clusters) {
    out << std::left << std::setw(9) << c.cluster << std::setw(8) << c.points << std::setw(6)
        << c.candidates.size();
    if (c.winner < 0) {
      out << "-               -         -                           -         "
          << Fixed(Norm(c.mean_prediction)) << "        -   " << c.note << "\n";
      continue;
    }
    int agreeing = 0;
    for (const SupervisionCandidate& s : c.candidates) agreeing += s.agrees_with_winner ? 1 : 0;
    const int source = c.candidates[static_cast<std::size_t>(c.winner)].source;
    const std::string winner =
        std::to_string(c.winner) + " (" +
        (source == 0 ? "internal" : (source > 0 ? "t+" : "t") + std::to_string(source)) + ")";
    const std::string target =
        "(" + Fixed(c.target[0]) + ", " + Fixed(c.target[1]) + ", " + Fixed(c.target[2]) + ")";
    out << std::setw(16) << winner << std::setw(10) << agreeing << std::setw(28) << target
        << std::setw(10) << Fixed(Norm(c.target)) << std::setw(13) << Fixed(Norm(c.mean_prediction))
        << Fixed(c.mean_error, 4) << "\n";
  }
  return out.str();
}

}  // namespace teflow
