#include "teflow/train/trainer.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/progress.hpp"
#include "teflow/dist/gradient_averager.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/dist/shard.hpp"
#include "teflow/eval/evaluate_backbone.hpp"
#include "teflow/nn/sync_batch_norm.hpp"
#include "teflow/train/augment.hpp"
#include "teflow/train/model_file.hpp"
#include "teflow/train/step_profile.hpp"
#include "teflow/viz/loss_curve.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

struct Sample {
  const Scene* scene;
  int64_t t;
};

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

// Where training stands; everything a checkpoint holds besides the model and the optimizer.
struct Progress {
  int64_t epoch = 0;         // epoch in progress
  int64_t batches_done = 0;  // batches of that epoch finished (== per_epoch: the epoch is done)
  int64_t steps = 0;
  int64_t skipped = 0, constant = 0;
  double epoch_loss = 0;
  int64_t epoch_steps = 0;
  double best_value = std::nan("");
  int64_t best_step = -1, best_epoch = -1;
  int64_t global_batch =
      0;  // windows per step over all ranks (0: a checkpoint from before it was recorded)
};

void SaveCheckpoint(Backbone& backbone,
                    torch::optim::Optimizer& optimizer,
                    const Progress& p,
                    const std::string& config,
                    const fs::path& path) {
  torch::serialize::OutputArchive model, opt, root;
  root.write("config", c10::IValue(config));
  backbone.save(model);
  optimizer.save(opt);
  root.write("model", model);
  root.write("optimizer", opt);
  const auto i64 = [](int64_t v) { return torch::tensor(v, torch::kInt64); };
  const auto f64 = [](double v) { return torch::tensor(v, torch::kFloat64); };
  root.write("epoch", i64(p.epoch));
  root.write("batches_done", i64(p.batches_done));
  root.write("steps", i64(p.steps));
  root.write("skipped", i64(p.skipped));
  root.write("constant", i64(p.constant));
  root.write("epoch_loss", f64(p.epoch_loss));
  root.write("epoch_steps", i64(p.epoch_steps));
  root.write("best_value", f64(p.best_value));
  root.write("best_step", i64(p.best_step));
  root.write("best_epoch", i64(p.best_epoch));
  root.write("global_batch", i64(p.global_batch));
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  {
    std::lock_guard<std::mutex> lock(generator.mutex());
    root.write("cpu_rng_state", generator.get_state());
  }
  SaveArchiveAtomically(root, path.string());
}

// The first line where two configurations differ, as "line N: 'a' here, 'b' in the checkpoint".
std::string FirstDifference(const std::string& now, const std::string& then) {
  std::istringstream a(now), b(then);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool more_a = static_cast<bool>(std::getline(a, la)),
               more_b = static_cast<bool>(std::getline(b, lb));
    if (!more_a && !more_b) return "";
    if (!more_a) la = "<end>";
    if (!more_b) lb = "<end>";
    if (la != lb)
      return "line " + std::to_string(line) + ": '" + la + "' now, '" + lb + "' in the checkpoint";
  }
}

// `config` (the runner's "train:\n  key: value" sections) without the train section's batch_size
// line: a checkpoint that records its global batch is checked against that instead, so a run may
// resume on another number of ranks with the batch per rank that keeps the global batch.
std::string WithoutTrainBatchSize(const std::string& config) {
  std::istringstream in(config);
  std::string out, line;
  bool in_train = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != ' ') in_train = line == "train:";
    if (in_train && line.rfind("  batch_size: ", 0) == 0) continue;
    out += line + "\n";
  }
  return out;
}

Progress LoadCheckpoint(Backbone& backbone,
                        torch::optim::Optimizer& optimizer,
                        const std::string& config,
                        const fs::path& path) {
  torch::serialize::InputArchive root, model, opt;
  try {
    root.load_from(path.string());
  } catch (const c10::Error& e) {
    throw DataError(path.generic_string() + ": not a readable teflow checkpoint (" +
                    e.what_without_backtrace() +
                    "); delete it to train this variant from the start");
  }
  torch::Tensor recorded_batch;  // checked by the caller against ranks x batch size
  const bool global_batch_recorded = root.try_read("global_batch", recorded_batch);
  if (c10::IValue stored; !config.empty() && root.try_read("config", stored) && stored.isString()) {
    const std::string difference =
        global_batch_recorded ? FirstDifference(WithoutTrainBatchSize(config),
                                                WithoutTrainBatchSize(stored.toStringRef()))
                              : FirstDifference(config, stored.toStringRef());
    if (!difference.empty()) {
      throw ConfigError(
          path.generic_string() + " was written under another configuration (" + difference +
          "); --resume continues only the same run: restore the settings, or delete the variant's "
          "folder to train it again");
    }
  }
  root.read("model", model);
  root.read("optimizer", opt);
  backbone.load(model);
  optimizer.load(opt);
  Progress p;
  // A fresh tensor per key: try_read() into a defined tensor would set_() its storage instead.
  const auto i64 = [&](const char* key, int64_t& out) {
    torch::Tensor v;
    if (root.try_read(key, v)) out = v.item<int64_t>();
  };
  const auto f64 = [&](const char* key, double& out) {
    torch::Tensor v;
    if (root.try_read(key, v)) out = v.item<double>();
  };
  i64("epoch", p.epoch);
  i64("steps", p.steps);
  // Checkpoints of earlier versions were written at the end of an epoch only.
  p.batches_done = std::numeric_limits<int64_t>::max();
  i64("batches_done", p.batches_done);
  i64("skipped", p.skipped);
  i64("constant", p.constant);
  f64("epoch_loss", p.epoch_loss);
  i64("epoch_steps", p.epoch_steps);
  f64("best_value", p.best_value);
  i64("best_step", p.best_step);
  i64("best_epoch", p.best_epoch);
  i64("global_batch", p.global_batch);
  if (torch::Tensor v; root.try_read("cpu_rng_state", v)) {
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(v);
  }
  return p;
}

// One line of validation.csv: epoch, step and every metric value (header on the first line).
void AppendValidation(const fs::path& path, const EvalReport& report, int64_t epoch, int64_t step) {
  const bool header = !fs::exists(path) || fs::file_size(path) == 0;
  std::ofstream out(path, std::ios::app);
  if (header) {
    out << "epoch,step";
    for (const MetricValue& m : report.values) out << "," << m.key;
    out << "\n";
  }
  out << epoch << "," << step;
  for (const MetricValue& m : report.values) out << "," << ShortestDouble(m.value);
  out << "\n";
}

void WriteBest(Backbone& backbone,
               const ModelRecord& record,
               const fs::path& dir,
               const std::string& monitor,
               const Progress& p) {
  SaveModelFile(backbone, record, (dir / "best.pt").string());
  WriteFileAtomically((dir / "best.json").string(),
                      "{\"monitor\": " + JsonString(monitor) +
                          ", \"value\": " + JsonNumber(p.best_value) +
                          ", \"epoch\": " + std::to_string(p.best_epoch) +
                          ", \"step\": " + std::to_string(p.best_step) + "}\n");
}

}  // namespace

double LearningRate(const TrainSection& t, int64_t epoch) {
  const SchedulerSection& s = t.scheduler();
  if (s.name() == "step" && s.step_size() > 0) {
    return t.lr() * std::pow(s.gamma(), static_cast<double>(epoch / s.step_size()));
  }
  if (s.name() == "cosine") {
    const int64_t w = s.warmup_epochs();
    if (epoch < w) return t.lr() * static_cast<double>(epoch + 1) / static_cast<double>(w);
    const double min_lr = s.min_lr_factor() * t.lr();
    const double span = static_cast<double>(std::max<int64_t>(1, t.epochs() - w));
    return min_lr +
           0.5 * (t.lr() - min_lr) * (1.0 + std::cos(M_PI * static_cast<double>(epoch - w) / span));
  }
  return t.lr();
}

WindowOptions WindowsFor(const BackboneNeeds& backbone,
                         const SupervisorNeeds& supervisor,
                         const std::vector<double>& range) {
  int64_t history = 0;
  for (int o : backbone.frames) history = std::max<int64_t>(history, -o);
  for (int o : supervisor.frames) history = std::max<int64_t>(history, -o);
  WindowOptions w;
  w.history(history)
      .range(range)
      .with_ground_truth(supervisor.ground_truth)
      .stored_flow(supervisor.stored_flow);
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
    for (int64_t frame : TargetFrames(scene->size(), job.window.history()))
      samples.push_back({scene, frame});
  if (samples.empty()) {
    throw DataError("train " + job.label + ": no scene has a target frame with " +
                    std::to_string(job.window.history()) + " past frames and a next frame");
  }
  ProcessGroup* const group = job.group;
  const int world = group ? group->world_size() : 1, rank = group ? group->rank() : 0;
  const bool writer =
      rank == 0;  // the one rank that writes files, scores the validation and draws progress
  const int64_t batch = std::max<int64_t>(1, t.batch_size());
  const int64_t per_epoch = ShardedStepsPerEpoch(samples.size(), batch, world);
  int64_t total = per_epoch * t.epochs();
  if (t.max_steps() > 0) total = std::min(total, t.max_steps());
  const ValidationSection& val = t.validation();
  const bool validating = val.every() > 0 && !job.validation_scenes.empty();
  std::vector<EvalFrame> validation_frames;
  if (validating) {
    // The monitored key must exist before an epoch is spent finding out that it does not.
    const EvalReport probe = Evaluator(job.validation_metrics).Report();
    if (std::none_of(probe.values.begin(), probe.values.end(), [&](const MetricValue& m) {
          return m.key == val.monitor();
        })) {
      std::string keys;
      for (const MetricValue& m : probe.values) keys += (keys.empty() ? "" : ", ") + m.key;
      throw ConfigError("train.validation.monitor: '" + val.monitor() +
                        "' is not a value of the validation metrics; " + "available: " + keys);
    }
    validation_frames =
        EvalFrames(job.validation_scenes, job.validation_window.history(), val.max_frames());
  }

  std::vector<torch::Tensor> params = backbone.parameters();
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  if (t.optimizer() == "adam") {
    optimizer = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(t.lr()));
  } else if (t.optimizer() == "adamw") {
    optimizer = std::make_unique<torch::optim::AdamW>(params, torch::optim::AdamWOptions(t.lr()));
  } else {
    throw ConfigError("train.optimizer: '" + t.optimizer() + "' is not one of: adam, adamw");
  }
  const fs::path dir(job.output_dir);
  fs::create_directories(dir);
  const fs::path checkpoint = dir / "checkpoint.pt";
  ModelRecord record = job.model;  // written into best.pt and model.pt
  if (!record.name.empty()) record.window_history = job.window.history();
  const fs::path validation_csv = dir / "validation.csv";
  TrainResult result;
  result.last_loss = std::nan("");  // until an epoch ends in this call
  Progress p;
  torch::manual_seed(static_cast<uint64_t>(t.seed()));
  if (job.resume && fs::exists(checkpoint)) {
    p = LoadCheckpoint(backbone, *optimizer, job.config_yaml, checkpoint);
    if (p.global_batch > 0 && p.global_batch != batch * world) {
      throw ConfigError(
          checkpoint.generic_string() + " was trained with " + std::to_string(p.global_batch) +
          " windows per step over all ranks; this run has " + std::to_string(batch * world) + " (" +
          std::to_string(world) + " rank(s) x train.batch_size " + std::to_string(batch) +
          "): --resume needs the same global batch (on another number of ranks, set "
          "train.batch_size to keep it)");
    }
    result.resumed_from_step = p.steps;
    if (writer) {
      CutLog(dir / "metrics.jsonl", p.steps, false);
      CutLog(dir / "metrics.csv", p.steps, true);
      CutLog(validation_csv, p.steps, true);
    }
    if (p.batches_done >= per_epoch) {  // the checkpoint closed its epoch
      ++p.epoch;
      p.batches_done = 0;
      p.epoch_loss = 0;
      p.epoch_steps = 0;
    }
    TEFLOW_LOG(kInfo) << "train " << job.label << ": resumed from " << checkpoint.generic_string()
                      << " at step " << p.steps << " (epoch " << p.epoch + 1 << ", "
                      << p.batches_done << " of " << per_epoch << " steps done)";
  } else if (writer) {
    fs::remove(validation_csv);
    fs::remove(dir / "best.pt");
    fs::remove(dir / "best.json");
  }
  p.global_batch = batch * world;
  const bool sync_batch_norm = group != nullptr && t.sync_batch_norm();
  if (sync_batch_norm && writer) {
    TEFLOW_LOG(kInfo) << "train " << job.label << ": batch norm synchronised over " << world
                      << " ranks";
  }
  std::unique_ptr<GradientAverager> averager;
  if (group) {  // every rank starts from rank 0's weights and batch-norm statistics
    BroadcastFromRankZero(backbone, *group);
    // Synchronised batch norms all-reduce inside the backward; bucket all-reduces started by hooks
    // during the backward could then be ordered differently on two ranks, so they wait for its end.
    averager = std::make_unique<GradientAverager>(params,
                                                  *group,
                                                  GradientAverager::kDefaultBucketBytes,
                                                  /*overlap=*/!sync_batch_norm);
  }
  const auto mode = result.resumed_from_step >= 0 ? std::ios::app : std::ios::trunc;
  std::ofstream jsonl, csv;  // rank 0 only: the other ranks' streams stay closed and ignore writes
  if (writer) {
    jsonl.open(dir / "metrics.jsonl", mode);
    csv.open(dir / "metrics.csv", mode);
  }
  bool csv_header = result.resumed_from_step > 0;
  const int64_t kill_at = FaultKillStep();
  const std::string curve_title = "train " + job.label;
  const auto draw_curve = [&]() {
    if (!writer) return;
    jsonl.flush();
    csv.flush();
    try {
      WriteLossCurve((dir / "metrics.csv").string(),
                     validation_csv.string(),
                     val.monitor(),
                     (dir / "loss.png").string(),
                     curve_title);
    } catch (const Error& e) {  // a picture must never stop training
      TEFLOW_LOG(kWarn) << "train " << job.label << ": loss.png not drawn: " << e.what();
    }
  };

  backbone.train();
  const auto start = std::chrono::steady_clock::now();
  ProgressBar::Options bar_options;
  if (!writer) bar_options.stream = nullptr;  // rank 0 draws the job's progress
  ProgressBar bar("train " + job.label, static_cast<long>(total), bar_options);
  StepProfile profile;  // this call's steps (a resumed run profiles the steps after the resume)
  if (p.steps > 0) bar.Advance(static_cast<long>(p.steps), "resumed");
  for (; p.epoch < t.epochs() && p.steps < total;
       ++p.epoch, p.batches_done = 0, p.epoch_loss = 0, p.epoch_steps = 0) {
    const int64_t epoch = p.epoch;
    const double lr = LearningRate(t, epoch);
    for (auto& param_group : optimizer->param_groups()) param_group.options().set_lr(lr);
    std::vector<std::size_t> order(samples.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::mt19937_64 rng(static_cast<uint64_t>(t.seed()) * 1000003u + static_cast<uint64_t>(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    for (int64_t& b = p.batches_done; b < per_epoch && p.steps < total;) {
      StepTimer timer(profile);
      if (group) group->MarkStep(p.steps + 1);
      Batch windows;
      // The augmentation of a step depends only on (seed, epoch, step in the epoch[, rank]): a
      // resumed run draws the same.
      std::vector<uint64_t> seed_words{
          static_cast<uint64_t>(t.seed()), static_cast<uint64_t>(epoch), static_cast<uint64_t>(b)};
      if (world > 1) seed_words.push_back(static_cast<uint64_t>(rank));
      std::seed_seq augment_seed(seed_words.begin(), seed_words.end());
      std::mt19937_64 augment_rng(augment_seed);
      for (const std::size_t i : RankBatch(order, b, batch, rank, world)) {
        const Sample& s = samples[i];
        windows.windows.push_back(BuildWindow(*s.scene, s.t, job.window));
        if (t.augment().enabled()) AugmentWindow(windows.windows.back(), t.augment(), augment_rng);
      }
      timer.Lap("window");
      optimizer->zero_grad();
      if (averager) averager->BeginStep();
      std::vector<torch::Tensor> flow;
      {
        sparse::SyncBatchNormScope scope(sync_batch_norm ? group : nullptr);
        flow = backbone.Forward(windows);
      }
      timer.Lap("forward");
      const std::vector<LossTerm> terms = supervisor.Compute(windows, flow);
      const torch::Tensor loss = TotalLoss(terms);
      const double local_value = loss.item<double>();
      timer.Lap("supervision");
      // What every rank must agree on: skip (any loss non-finite), no update (no loss depends on
      // the prediction), the logged loss (the mean over the ranks).
      bool non_finite = !std::isfinite(local_value), any_gradient = loss.requires_grad();
      double value = local_value;
      if (group) {
        std::vector<torch::Tensor> agree{torch::tensor(
            {non_finite ? 1.0 : 0.0, any_gradient ? 1.0 : 0.0, non_finite ? 0.0 : local_value},
            torch::kFloat64)};
        group->AllReduceSum(agree);
        const torch::Tensor sums = agree.front();
        non_finite = sums[0].item<double>() > 0;
        any_gradient = sums[1].item<double>() > 0;
        value = non_finite ? std::nan("") : sums[2].item<double>() / world;
      }
      ++p.steps;
      ++b;
      if (non_finite) {
        ++p.skipped;
        TEFLOW_LOG(kWarn) << "train " << job.label << ": step " << p.steps
                          << " has a non-finite loss; skipped";
      } else if (!any_gradient) {
        // No term depends on the prediction in this batch (e.g. only the dynamic cluster loss is
        // on and the windows have no dynamic cluster): nothing to learn from; the step counts.
        ++p.constant;
        p.epoch_loss += value;
        ++p.epoch_steps;
      } else {
        if (loss.requires_grad()) {
          loss.backward();
        } else if (sync_batch_norm) {
          // A rank without a gradient contributes zeros, and must still meet the other ranks in the
          // synchronised batch norms' backward all-reduces: a zero through the prediction.
          torch::Tensor zero;
          for (const torch::Tensor& f : flow)
            if (f.requires_grad()) zero = zero.defined() ? zero + f.sum() * 0 : f.sum() * 0;
          if (zero.defined()) zero.backward();
        }
        if (averager) averager->FinishStep();
        timer.Lap("backward");
        if (t.grad_clip() > 0) torch::nn::utils::clip_grad_norm_(params, t.grad_clip());
        optimizer->step();
        timer.Lap("optimizer");
        p.epoch_loss += value;
        ++p.epoch_steps;
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      jsonl << "{\"epoch\": " << epoch << ", \"step\": " << p.steps
            << ", \"lr\": " << JsonNumber(lr) << ", \"loss\": " << JsonNumber(value);
      std::vector<double> term_values;
      for (const LossTerm& term : terms) term_values.push_back(term.value.item<double>());
      for (std::size_t k = 0; k < terms.size(); ++k)
        jsonl << ", \"" << terms[k].name << "\": " << JsonNumber(term_values[k]);
      jsonl << ", \"seconds\": " << JsonNumber(seconds) << "}\n";
      if (!csv_header) {
        csv << "epoch,step,lr,loss";
        for (const LossTerm& term : terms) csv << "," << term.name;
        csv << ",seconds\n";
        csv_header = true;
      }
      csv << epoch << "," << p.steps << "," << ShortestDouble(lr) << "," << ShortestDouble(value);
      for (double v : term_values) csv << "," << ShortestDouble(v);
      csv << "," << ShortestDouble(seconds) << "\n";
      std::ostringstream postfix;
      postfix.precision(4);
      postfix << "epoch " << epoch + 1 << "/" << t.epochs() << " loss=" << value;
      bar.Advance(1, postfix.str());
      const bool epoch_ends = b == per_epoch || p.steps == total;
      if (writer && t.checkpoint_every() > 0 && p.steps % t.checkpoint_every() == 0 &&
          !epoch_ends) {
        jsonl.flush();
        csv.flush();
        SaveCheckpoint(backbone, *optimizer, p, job.config_yaml, checkpoint);
      }
      timer.Lap("logging");
      profile.CountStep();
      if (p.steps == kill_at) {
        jsonl.flush();
        csv.flush();
        std::raise(SIGKILL);
      }
    }
    // End of the epoch: validate when due (and after the last), then the checkpoint and the curves.
    StepTimer epoch_end(profile);
    const bool last = epoch + 1 == t.epochs() || p.steps >= total;
    const bool validate_now = validating && ((epoch + 1) % val.every() == 0 || last);
    if (validate_now) {
      if (group)
        BroadcastFromRankZero(backbone, *group);  // every rank validates with rank 0's model
      EvalReport report = EvaluateBackbone(backbone,
                                           validation_frames,
                                           job.validation_window,
                                           job.validation_metrics,
                                           job.label + " validation",
                                           {},
                                           group);
      backbone.train();
      if (writer) {
        // validation.csv logs quality only: wall times (runtime.*) differ between identical runs,
        // and a resumed run must log exactly the values of an uninterrupted one.
        report.values.erase(
            std::remove_if(report.values.begin(),
                           report.values.end(),
                           [](const MetricValue& m) { return m.key.rfind("runtime.", 0) == 0; }),
            report.values.end());
        ++result.validations;
        const double value = report.Value(val.monitor());
        AppendValidation(validation_csv, report, epoch, p.steps);
        const bool better =
            std::isfinite(value) && (!std::isfinite(p.best_value) || value < p.best_value);
        TEFLOW_LOG(kInfo) << "train " << job.label << ": validation after epoch " << epoch + 1
                          << " (step " << p.steps << ", " << report.frames << " frames"
                          << (group ? " shared by " + std::to_string(world) + " ranks" : "")
                          << "): " << val.monitor() << " = " << ShortestDouble(value)
                          << (better ? " (best so far -> best.pt)" : "");
        if (better) {
          p.best_value = value;
          p.best_step = p.steps;
          p.best_epoch = epoch;
          WriteBest(backbone, record, dir, val.monitor(), p);
        }
      }
      if (group) group->Barrier(kStageWait);  // the others wait while rank 0 writes best.pt
    }
    epoch_end.Lap("validation");
    p.batches_done = per_epoch;
    if (writer) SaveCheckpoint(backbone, *optimizer, p, job.config_yaml, checkpoint);
    draw_curve();
    epoch_end.Lap("checkpoint");
    result.last_loss =
        p.epoch_steps > 0 ? p.epoch_loss / static_cast<double>(p.epoch_steps) : std::nan("");
  }
  bar.Finish();
  if (writer && profile.steps() > 0) {
    WriteFileAtomically((dir / "step_profile.json").string(), profile.Json());
    TEFLOW_LOG(kInfo) << "train " << job.label << ": " << profile.Summary()
                      << " (-> step_profile.json)";
  }
  if (writer) {
    SaveModelFile(backbone, record, (dir / "model.pt").string());
  }
  result.steps = p.steps;
  result.skipped_steps = p.skipped;
  result.constant_steps = p.constant;
  result.best_step = p.best_step;
  result.best_epoch = p.best_epoch;
  result.best_value = p.best_value;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace teflow
