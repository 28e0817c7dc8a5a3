#include "teflow/train/checkpoint.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <mutex>
#include <sstream>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/train/model_file.hpp"

namespace teflow {
namespace {

// The first line where two configurations differ, as "line N: 'a' now, 'b' in the checkpoint".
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

}  // namespace

void SaveCheckpoint(Backbone& backbone,
                    torch::optim::Optimizer& optimizer,
                    const TrainProgress& p,
                    const std::string& config,
                    const std::string& path) {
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
  SaveArchiveAtomically(root, path);
}

TrainProgress LoadCheckpoint(Backbone& backbone,
                             torch::optim::Optimizer& optimizer,
                             const std::string& config,
                             const std::string& path) {
  torch::serialize::InputArchive root, model, opt;
  try {
    root.load_from(path);
  } catch (const c10::Error& e) {
    throw DataError(path + ": not a readable teflow checkpoint (" + e.what_without_backtrace() +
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
          path + " was written under another configuration (" + difference +
          "); --resume continues only the same run: restore the settings, or delete the variant's "
          "folder to train it again");
    }
  }
  root.read("model", model);
  root.read("optimizer", opt);
  backbone.load(model);
  optimizer.load(opt);
  TrainProgress p;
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

}  // namespace teflow
