#include "teflow/train/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <torch/torch.h>

#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/progress.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

struct Sample {
  const Scene* scene;
  int64_t t;
};

// Saves `archive` to `path` through a temporary file and a rename (never a half-written file).
void SaveAtomically(torch::serialize::OutputArchive& archive, const fs::path& path) {
  const fs::path tmp = path.string() + ".tmp";
  archive.save_to(tmp.string());
  fs::rename(tmp, path);
}

// Keeps the lines of a metrics log that belong to steps <= `last_step` (and the CSV header).
void CutLog(const fs::path& path, int64_t last_step, bool csv) {
  std::ifstream in(path);
  if (!in) return;
  std::string line, kept;
  bool header = csv;
  while (std::getline(in, line)) {
    if (header) {
      kept += line + "\n";
      header = false;
      continue;
    }
    int64_t step = -1;
    if (csv) {
      const std::size_t comma = line.find(',');
      if (comma != std::string::npos) step = std::atoll(line.c_str() + comma + 1);
    } else {
      const std::size_t at = line.find("\"step\": ");
      if (at != std::string::npos) step = std::atoll(line.c_str() + at + 8);
    }
    if (step >= 1 && step <= last_step) kept += line + "\n";
  }
  in.close();
  std::ofstream(path, std::ios::trunc) << kept;
}

int64_t FaultKillStep() {
  const char* v = std::getenv("TEFLOW_FAULT_KILL_AT_STEP");
  return v ? std::atoll(v) : -1;
}

double LearningRate(const TrainSection& t, int64_t epoch) {
  if (t.scheduler().name() == "step" && t.scheduler().step_size() > 0) {
    return t.lr() * std::pow(t.scheduler().gamma(), static_cast<double>(epoch / t.scheduler().step_size()));
  }
  return t.lr();
}

}  // namespace

WindowOptions WindowsFor(const BackboneNeeds& backbone, const SupervisorNeeds& supervisor, const std::vector<double>& range) {
  int64_t history = 0;
  for (int o : backbone.frames) history = std::max<int64_t>(history, -o);
  for (int o : supervisor.frames) history = std::max<int64_t>(history, -o);
  WindowOptions w;
  w.history(history).range(range);
  return w;
}

std::vector<double> PointCloudRange(const ConfigNode& model_options) {
  std::vector<double> range;
  if (const ConfigNode* n = model_options.Find("point_cloud_range")) {
    for (const ConfigNode& item : n->items()) range.push_back(item.AsDouble());
  }
  return range;
}

TrainResult Train(Backbone& backbone, Supervisor& supervisor, const TrainJob& job) {
  const TrainSection& t = job.train;
  std::vector<Sample> samples;
  for (const Scene* scene : job.scenes)
    for (int64_t frame : TargetFrames(scene->size(), job.window.history())) samples.push_back({scene, frame});
  if (samples.empty()) {
    throw DataError("train " + job.label + ": no scene has a target frame with " + std::to_string(job.window.history()) +
                    " past frames and a next frame");
  }
  const int64_t batch = std::max<int64_t>(1, t.batch_size());
  const int64_t per_epoch = (static_cast<int64_t>(samples.size()) + batch - 1) / batch;
  int64_t total = per_epoch * t.epochs();
  if (t.max_steps() > 0) total = std::min(total, t.max_steps());

  std::vector<torch::Tensor> params = backbone.parameters();
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  if (t.optimizer() == "adam") {
    optimizer = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(t.lr()));
  } else if (t.optimizer() == "adamw") {
    optimizer = std::make_unique<torch::optim::AdamW>(params, torch::optim::AdamWOptions(t.lr()));
  } else {
    throw ConfigError("train.optimizer: '" + t.optimizer() + "' is not one of: adam, adamw");
  }
  fs::create_directories(job.output_dir);
  const fs::path checkpoint = fs::path(job.output_dir) / "checkpoint.pt";
  TrainResult result;
  int64_t first_epoch = 0;
  if (job.resume && fs::exists(checkpoint)) {
    torch::serialize::InputArchive root, model, opt;
    root.load_from(checkpoint.string());
    root.read("model", model);
    root.read("optimizer", opt);
    backbone.load(model);
    optimizer->load(opt);
    torch::Tensor epoch, steps;
    root.read("epoch", epoch);
    root.read("steps", steps);
    first_epoch = epoch.item<int64_t>() + 1;
    result.steps = result.resumed_from_step = steps.item<int64_t>();
    CutLog(fs::path(job.output_dir) / "metrics.jsonl", result.steps, false);
    CutLog(fs::path(job.output_dir) / "metrics.csv", result.steps, true);
    TEFLOW_LOG(kInfo) << "train " << job.label << ": resumed from " << checkpoint.generic_string() << " (epoch "
                      << first_epoch << " done, step " << result.steps << ")";
  }
  const auto mode = result.resumed_from_step >= 0 ? std::ios::app : std::ios::trunc;
  std::ofstream jsonl(fs::path(job.output_dir) / "metrics.jsonl", mode);
  std::ofstream csv(fs::path(job.output_dir) / "metrics.csv", mode);
  bool csv_header = result.resumed_from_step > 0;
  const int64_t kill_at = FaultKillStep();

  torch::manual_seed(static_cast<uint64_t>(t.seed()));
  backbone.train();
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("train " + job.label, static_cast<long>(total));
  if (result.steps > 0) bar.Advance(static_cast<long>(result.steps), "resumed");
  double epoch_loss = 0;
  int64_t epoch_steps = 0;
  for (int64_t epoch = first_epoch; epoch < t.epochs() && result.steps < total; ++epoch) {
    const double lr = LearningRate(t, epoch);
    for (auto& group : optimizer->param_groups()) group.options().set_lr(lr);
    std::vector<std::size_t> order(samples.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::mt19937_64 rng(static_cast<uint64_t>(t.seed()) * 1000003u + static_cast<uint64_t>(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    epoch_loss = 0;
    epoch_steps = 0;
    for (int64_t b = 0; b < per_epoch && result.steps < total; ++b) {
      Batch windows;
      for (int64_t i = b * batch; i < std::min<int64_t>((b + 1) * batch, static_cast<int64_t>(order.size())); ++i) {
        const Sample& s = samples[order[static_cast<std::size_t>(i)]];
        windows.windows.push_back(BuildWindow(*s.scene, s.t, job.window));
      }
      optimizer->zero_grad();
      const std::vector<torch::Tensor> flow = backbone.Forward(windows);
      const std::vector<LossTerm> terms = supervisor.Compute(windows, flow);
      const torch::Tensor loss = TotalLoss(terms);
      const double value = loss.item<double>();
      ++result.steps;
      if (!std::isfinite(value)) {
        ++result.skipped_steps;
        TEFLOW_LOG(kWarn) << "train " << job.label << ": step " << result.steps << " has a non-finite loss; skipped";
      } else if (!loss.requires_grad()) {
        // No term depends on the prediction in this batch (e.g. only the dynamic cluster loss is
        // on and the windows have no dynamic cluster): nothing to learn from; the step counts.
        ++result.constant_steps;
        epoch_loss += value;
        ++epoch_steps;
      } else {
        loss.backward();
        if (t.grad_clip() > 0) torch::nn::utils::clip_grad_norm_(params, t.grad_clip());
        optimizer->step();
        epoch_loss += value;
        ++epoch_steps;
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      jsonl << "{\"epoch\": " << epoch << ", \"step\": " << result.steps << ", \"lr\": " << JsonNumber(lr)
            << ", \"loss\": " << JsonNumber(value);
      std::vector<double> term_values;
      for (const LossTerm& term : terms) term_values.push_back(term.value.item<double>());
      for (std::size_t k = 0; k < terms.size(); ++k) jsonl << ", \"" << terms[k].name << "\": " << JsonNumber(term_values[k]);
      jsonl << ", \"seconds\": " << JsonNumber(seconds) << "}\n";
      if (!csv_header) {
        csv << "epoch,step,lr,loss";
        for (const LossTerm& term : terms) csv << "," << term.name;
        csv << ",seconds\n";
        csv_header = true;
      }
      csv << epoch << "," << result.steps << "," << ShortestDouble(lr) << "," << ShortestDouble(value);
      for (double v : term_values) csv << "," << ShortestDouble(v);
      csv << "," << ShortestDouble(seconds) << "\n";
      std::ostringstream postfix;
      postfix.precision(4);
      postfix << "epoch " << epoch + 1 << "/" << t.epochs() << " loss=" << value;
      bar.Advance(1, postfix.str());
      if (result.steps == kill_at) {
        jsonl.flush();
        csv.flush();
        std::raise(SIGKILL);
      }
    }
    jsonl.flush();
    csv.flush();
    torch::serialize::OutputArchive model, opt, root;
    backbone.save(model);
    optimizer->save(opt);
    root.write("model", model);
    root.write("optimizer", opt);
    root.write("epoch", torch::tensor(epoch));
    root.write("steps", torch::tensor(result.steps));
    SaveAtomically(root, checkpoint);
  }
  bar.Finish();
  torch::serialize::OutputArchive model;
  backbone.save(model);
  SaveAtomically(model, fs::path(job.output_dir) / "model.pt");
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.last_loss = epoch_steps > 0 ? epoch_loss / static_cast<double>(epoch_steps) : std::nan("");
  return result;
}

}  // namespace teflow
