#include "teflow/train/trainer.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "teflow/api/window_needs.hpp"
#include "teflow/core/blas_threads.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/dist/gradient_averager.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/dist/shard.hpp"
#include "teflow/nn/sync_batch_norm.hpp"
#include "teflow/train/augment.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/optimizer_factory.hpp"
#include "teflow/train/step_profile.hpp"
#include "teflow/train/window_cache.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

struct Sample {
  const Scene* scene;
  int64_t t;
};

// The run's fixed parts: who this rank is, the samples and how many steps they make.
struct Plan {
  std::vector<Sample> samples;
  ProcessGroup* group = nullptr;
  int world = 1, rank = 0;
  int64_t batch = 1;      // windows per step on this rank
  int64_t per_epoch = 0;  // steps per epoch
  int64_t total = 0;      // steps of the run
  bool sync_batch_norm = false;
};

Plan MakePlan(const TrainJob& job) {
  Plan plan;
  for (const Scene* scene : job.scenes)
    for (int64_t frame : SampleFrames(scene->size(), job.window.history()))
      plan.samples.push_back({scene, frame});
  if (plan.samples.empty()) {
    throw DataError("train " + job.label + ": no scene has a sample frame with " +
                    std::to_string(job.window.history()) + " past frames and a next frame");
  }
  plan.group = job.group;
  plan.world = plan.group ? plan.group->world_size() : 1;
  plan.rank = plan.group ? plan.group->rank() : 0;
  plan.batch = std::max<int64_t>(1, job.train.batch_size());
  plan.per_epoch = ShardedStepsPerEpoch(plan.samples.size(), plan.batch, plan.world);
  plan.total = plan.per_epoch * job.train.epochs();
  if (job.train.max_steps() > 0) plan.total = std::min(plan.total, job.train.max_steps());
  plan.sync_batch_norm = plan.group != nullptr && job.train.sync_batch_norm();
  return plan;
}

// The windows of batch `b` of an epoch shuffled as `order` (from `cache`, built when not there),
// augmented when the run augments. The augmentation of a step depends only on (seed, epoch, step in
// the epoch[, rank]): a resumed run draws the same.
Batch BuildBatch(const TrainJob& job,
                 const Plan& plan,
                 WindowCache& cache,
                 const std::vector<std::size_t>& order,
                 int64_t epoch,
                 int64_t b) {
  const TrainSection& t = job.train;
  std::vector<uint64_t> seed_words{
      static_cast<uint64_t>(t.seed()), static_cast<uint64_t>(epoch), static_cast<uint64_t>(b)};
  if (plan.world > 1) seed_words.push_back(static_cast<uint64_t>(plan.rank));
  std::seed_seq augment_seed(seed_words.begin(), seed_words.end());
  Mt19937_64 augment_rng(augment_seed);
  Batch windows;
  for (const std::size_t i : RankBatch(order, b, plan.batch, plan.rank, plan.world)) {
    const Sample& s = plan.samples[i];
    windows.windows.push_back(cache.Get(i, [&] { return BuildWindow(*s.scene, s.t, job.window); }));
    if (t.augment().enabled()) AugmentWindow(windows.windows.back(), t.augment(), augment_rng);
  }
  return windows;
}

// The model's side of one step: forward, supervise, and (unless the ranks agree to skip it)
// backward, gradient averaging, clipping and the optimizer step. Fills everything of the event but
// its position (epoch, step, lr, epoch_ends).
StepEvent ForwardSuperviseStep(Backbone& backbone,
                               Supervisor& supervisor,
                               torch::optim::Optimizer& optimizer,
                               const std::vector<torch::Tensor>& params,
                               GradientAverager* averager,
                               const Plan& plan,
                               double grad_clip,
                               const Batch& windows,
                               StepTimer& timer) {
  optimizer.zero_grad();
  if (averager) averager->BeginStep();
  BackboneOutputs outputs;
  {
    sparse::SyncBatchNormScope scope(plan.sync_batch_norm ? plan.group : nullptr);
    outputs = backbone.ForwardWithExtras(windows);
  }
  const std::vector<torch::Tensor>& flow = outputs.flow;
  timer.Lap("forward");
  const std::vector<LossTerm> terms = supervisor.ComputeWithExtras(windows, flow, outputs.extras);
  const torch::Tensor loss = TotalLoss(terms);
  const double local_value = loss.item<double>();
  timer.Lap("supervision");
  // What every rank must agree on: skip (any loss non-finite), no update (no loss depends on the
  // prediction), the logged loss (the mean over the ranks).
  bool non_finite = !std::isfinite(local_value), any_gradient = loss.requires_grad();
  double value = local_value;
  if (plan.group) {
    std::vector<torch::Tensor> agree{torch::tensor(
        {non_finite ? 1.0 : 0.0, any_gradient ? 1.0 : 0.0, non_finite ? 0.0 : local_value},
        torch::kFloat64)};
    plan.group->AllReduceSum(agree);
    const torch::Tensor sums = agree.front();
    non_finite = sums[0].item<double>() > 0;
    any_gradient = sums[1].item<double>() > 0;
    value = non_finite ? std::nan("") : sums[2].item<double>() / plan.world;
  }
  StepEvent event;
  event.loss = value;
  for (const LossTerm& term : terms) {
    event.term_names.push_back(term.name);
    event.term_values.push_back(term.value.item<double>());
  }
  if (non_finite) {
    event.outcome = StepEvent::Outcome::kSkipped;
  } else if (!any_gradient) {
    // No term depends on the prediction in this batch (e.g. only the dynamic cluster loss is on and
    // the windows have no dynamic cluster): nothing to learn from; the step counts.
    event.outcome = StepEvent::Outcome::kConstant;
  } else {
    if (loss.requires_grad()) {
      loss.backward();
    } else if (plan.sync_batch_norm) {
      // A rank without a gradient contributes zeros, and must still meet the other ranks in the
      // synchronised batch norms' backward all-reduces: a zero through the prediction.
      torch::Tensor zero;
      for (const torch::Tensor& f : flow)
        if (f.requires_grad()) zero = zero.defined() ? zero + f.sum() * 0 : f.sum() * 0;
      if (zero.defined()) zero.backward();
    }
    if (averager) averager->FinishStep();
    timer.Lap("backward");
    if (grad_clip > 0) torch::nn::utils::clip_grad_norm_(params, grad_clip);
    optimizer.step();
    timer.Lap("optimizer");
  }
  return event;
}

// Continues from the checkpoint: the progress it recorded, the logs' cut and the message.
TrainProgress Resume(Backbone& backbone,
                     torch::optim::Optimizer& optimizer,
                     const TrainJob& job,
                     const Plan& plan,
                     const fs::path& checkpoint) {
  TrainProgress p =
      LoadCheckpoint(backbone, optimizer, job.config_yaml, checkpoint.generic_string());
  const int64_t global_batch = plan.batch * plan.world;
  if (p.global_batch > 0 && p.global_batch != global_batch) {
    throw ConfigError(
        checkpoint.generic_string() + " was trained with " + std::to_string(p.global_batch) +
        " windows per step over all ranks; this run has " + std::to_string(global_batch) + " (" +
        std::to_string(plan.world) + " rank(s) x train.batch_size " + std::to_string(plan.batch) +
        "): --resume needs the same global batch (on another number of ranks, set "
        "train.batch_size to keep it)");
  }
  if (p.batches_done >= plan.per_epoch) {  // the checkpoint closed its epoch
    ++p.epoch;
    p.batches_done = 0;
    p.epoch_loss = 0;
    p.epoch_steps = 0;
  }
  TEFLOW_LOG(kInfo) << "train " << job.label << ": resumed from " << checkpoint.generic_string()
                    << " at step " << p.steps << " (epoch " << p.epoch + 1 << ", " << p.batches_done
                    << " of " << plan.per_epoch << " steps done)";
  return p;
}

// The sample order of `epoch`: a shuffle that depends only on (seed, epoch), so a resumed run
// draws the same.
std::vector<std::size_t> EpochOrder(std::size_t samples, int64_t seed, int64_t epoch) {
  std::vector<std::size_t> order(samples);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(static_cast<uint64_t>(seed) * 1000003u + static_cast<uint64_t>(epoch));
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

// The step's place in the running counters: a skipped step is counted (and warned about), every
// other one adds its loss to the epoch's mean.
void Account(TrainProgress& p, const StepEvent& step, const std::string& label) {
  if (step.outcome == StepEvent::Outcome::kSkipped) {
    ++p.skipped;
    TEFLOW_LOG(kWarn) << "train " << label << ": step " << p.steps
                      << " has a non-finite loss; skipped";
    return;
  }
  if (step.outcome == StepEvent::Outcome::kConstant) ++p.constant;
  p.epoch_loss += step.loss;
  ++p.epoch_steps;
}

// Data-parallel: every rank starts from rank 0's weights and batch-norm statistics, and averages
// its gradients in buckets. Synchronised batch norms all-reduce inside the backward; bucket
// all-reduces started by hooks during the backward could then be ordered differently on two ranks,
// so they wait for its end. nullptr for one process.
std::unique_ptr<GradientAverager> JoinRanks(Backbone& backbone,
                                            const std::vector<torch::Tensor>& params,
                                            const Plan& plan,
                                            const std::string& label) {
  if (!plan.group) return nullptr;
  if (plan.sync_batch_norm && plan.rank == 0) {
    TEFLOW_LOG(kInfo) << "train " << label << ": batch norm synchronised over " << plan.world
                      << " ranks";
  }
  BroadcastFromRankZero(backbone, *plan.group);
  return std::make_unique<GradientAverager>(params,
                                            *plan.group,
                                            GradientAverager::kDefaultBucketBytes,
                                            /*overlap=*/!plan.sync_batch_norm);
}

// One line on what the window cache held and served. Each rank caches the windows it drew itself
// (its slices of each epoch's shuffled order, so over the epochs up to the whole split, within its
// own budget); rank 0 reports its own.
void LogWindowCache(const WindowCache& cache, const Plan& plan, const std::string& label) {
  if (plan.rank != 0 || !cache.on() || cache.builds() + cache.hits() == 0) return;
  char mib[32];
  std::snprintf(mib, sizeof mib, "%.1f", static_cast<double>(cache.bytes()) / (1 << 20));
  TEFLOW_LOG(kInfo) << "train " << label << ": window cache" << (plan.world > 1 ? " of rank 0" : "")
                    << " held " << cache.cached() << " of " << plan.samples.size() << " windows ("
                    << mib << " MiB), served " << cache.hits() << " of "
                    << cache.hits() + cache.builds() << " draws"
                    << (cache.full() ? "; train.window_cache_mb was reached: the windows past it "
                                       "were built on every draw"
                                     : "");
}

// A stop asked for by a signal after step p.steps: checkpoint.pt of that step (unless the epoch's
// end has just written it), then StopRequested saying how to continue.
[[noreturn]] void StopForSignal(TrainContext& context,
                                const fs::path& checkpoint,
                                int64_t total_steps,
                                bool write_checkpoint) {
  const TrainProgress& p = context.progress;
  if (context.writer && write_checkpoint) {
    SaveCheckpoint(
        context.backbone, context.optimizer, p, context.job.config_yaml, checkpoint.string());
  }
  throw StopRequested(StopSignal(),
                      "train " + context.job.label + ": stopped by " + SignalName(StopSignal()) +
                          " at step " + std::to_string(p.steps) + " of " +
                          std::to_string(total_steps) + "; " + checkpoint.generic_string() +
                          " holds it: continue with --resume");
}

}  // namespace

TrainResult Train(Backbone& backbone, Supervisor& supervisor, const TrainJob& job) {
  const ScopedBlasThreads one_blas_thread(1);  // teflow/core/blas_threads.hpp says why
  const TrainSection& t = job.train;
  RequireExtraOutputs(
      backbone,
      job.model.name.empty() ? std::string("the backbone") : "backbone/" + job.model.name,
      supervisor.Needs(),
      "train");
  const Plan plan = MakePlan(job);
  ModelRecord record = job.model;  // written into best.pt and model.pt
  if (!record.name.empty()) record.window_history = job.window.history();
  // The standard observers, then the job's; the validator checks its monitor before any step.
  MetricsLog metrics_log;
  ProgressReporter progress_reporter;
  Validator validator(job, record);
  Checkpointer checkpointer(record);
  LossCurveDrawer loss_curve;
  StepProfileWriter profile_writer;
  std::vector<TrainObserver*> observers{
      &metrics_log, &progress_reporter, &validator, &checkpointer, &loss_curve, &profile_writer};
  observers.insert(observers.end(), job.observers.begin(), job.observers.end());

  const std::vector<torch::Tensor> params = backbone.parameters();
  const std::unique_ptr<torch::optim::Optimizer> optimizer =
      MakeOptimizer(t.optimizer(), params, t.lr());
  const std::unique_ptr<LearningRateSchedule> schedule = MakeSchedule(t);
  const fs::path dir(job.output_dir);
  fs::create_directories(dir);
  const fs::path checkpoint = dir / "checkpoint.pt";
  TrainResult result;
  result.last_loss = std::nan("");  // until an epoch ends in this call
  TrainProgress p;
  torch::manual_seed(static_cast<uint64_t>(t.seed()));
  if (job.resume && fs::exists(checkpoint)) {
    p = Resume(backbone, *optimizer, job, plan, checkpoint);
    result.resumed_from_step = p.steps;
  }
  p.global_batch = plan.batch * plan.world;
  const std::unique_ptr<GradientAverager> averager = JoinRanks(backbone, params, plan, job.label);

  StepProfile profile;  // this call's steps (a resumed run profiles the steps after the resume)
  TrainContext context{job, backbone, *optimizer, p, profile, plan.group};
  context.world = plan.world;
  context.rank = plan.rank;
  context.writer = plan.rank == 0;
  context.steps_per_epoch = plan.per_epoch;
  context.total_steps = plan.total;
  context.resumed_from_step = result.resumed_from_step;
  backbone.train();
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  WindowCache cache(plan.samples.size(), t.window_cache_mb() * (int64_t{1} << 20));
  for (TrainObserver* o : observers) o->OnStart(context);
  bool stopped = false;  // an observer asked to end the run
  for (; p.epoch < t.epochs() && p.steps < plan.total && !stopped;
       ++p.epoch, p.batches_done = 0, p.epoch_loss = 0, p.epoch_steps = 0) {
    const int64_t epoch = p.epoch;
    const double lr = schedule->At(epoch);
    for (auto& param_group : optimizer->param_groups()) param_group.options().set_lr(lr);
    const std::vector<std::size_t> order = EpochOrder(plan.samples.size(), t.seed(), epoch);
    for (int64_t& b = p.batches_done; b < plan.per_epoch && p.steps < plan.total && !stopped;) {
      StepTimer timer(profile);
      if (plan.group) plan.group->MarkStep(p.steps + 1);
      const Batch windows = BuildBatch(job, plan, cache, order, epoch, b);
      timer.Lap("window");
      StepEvent step = ForwardSuperviseStep(backbone,
                                            supervisor,
                                            *optimizer,
                                            params,
                                            averager.get(),
                                            plan,
                                            t.grad_clip(),
                                            windows,
                                            timer);
      ++p.steps;
      ++b;
      step.epoch = epoch;
      step.step = p.steps;
      step.lr = lr;
      step.epoch_ends = b == plan.per_epoch || p.steps == plan.total;
      Account(p, step, job.label);
      context.seconds = elapsed();
      {
        const StopCheckDeferral defer;  // a validation inside waits for the step's end
        for (TrainObserver* o : observers)
          stopped = o->OnStep(context, step) == TrainObserver::Decision::kStop || stopped;
      }
      timer.Lap("logging");
      profile.CountStep();
      // SIGTERM / SIGINT: stop after this step; an epoch's last step stops after its end below.
      if (StopSignal() != 0 && !step.epoch_ends)
        StopForSignal(context, checkpoint, plan.total, true);
    }
    // End of the epoch: validation when due (and after the last), the checkpoint, the curves. A
    // signal meanwhile waits for the checkpoint.
    {
      const StopCheckDeferral defer;
      StepTimer epoch_end(profile);
      const EpochEvent event{epoch, epoch + 1 == t.epochs() || p.steps >= plan.total || stopped};
      p.batches_done = plan.per_epoch;
      for (TrainObserver* o : observers) {
        o->OnEpochEnd(context, event);
        if (const std::string part = o->EpochEndPart(); !part.empty()) epoch_end.Lap(part);
      }
    }
    result.last_loss =
        p.epoch_steps > 0 ? p.epoch_loss / static_cast<double>(p.epoch_steps) : std::nan("");
    const bool more = epoch + 1 < t.epochs() && p.steps < plan.total && !stopped;
    if (StopSignal() != 0 && more) StopForSignal(context, checkpoint, plan.total, false);
  }
  for (TrainObserver* o : observers) o->OnFinish(context);
  LogWindowCache(cache, plan, job.label);
  result.steps = p.steps;
  result.skipped_steps = p.skipped;
  result.constant_steps = p.constant;
  result.validations = validator.validations();
  result.best_step = p.best_step;
  result.best_epoch = p.best_epoch;
  result.best_value = p.best_value;
  result.seconds = elapsed();
  return result;
}

}  // namespace teflow
