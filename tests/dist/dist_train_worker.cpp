// A rank of a small data-parallel training job, for test_distributed: a 3-16-16-3 MLP regresses a
// fixed nonlinear map on 24 windows of 32 points; the loss is a mean over the windows of the batch
// (per-window MSE), so W ranks with batch b must end where one process with batch W·b ends.
// With --bn a batch norm follows the first layer and each step runs the batch's windows as one
// forward (its statistics are the batch's); --sync-bn synchronises it over the ranks
// (teflow/nn/sync_batch_norm.hpp), so that W ranks again end where one process ends.
// The job comes from the launch variables (teflow/dist/launch_environment.hpp); without them it is
// one process. Writes the final parameters, then the buffers (the batch norm's running statistics),
// one value per line (%.9g), to <out>.<rank>.
//
//   dist_train_worker --out PREFIX [--batch 2] [--epochs 3] [--timeout-ms 20000]
//                     [--bucket-bytes N] [--no-overlap] [--bn [--sync-bn]] [--die-at STEP
//                     --die-rank R]
#include <torch/torch.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "teflow/dist/gradient_averager.hpp"
#include "teflow/dist/launch_environment.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/dist/shard.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/sync_batch_norm.hpp"

namespace {

struct Args {
  std::string out;
  int64_t batch = 2, epochs = 3, timeout_ms = 20000,
          bucket_bytes = teflow::GradientAverager::kDefaultBucketBytes;
  bool overlap = true, bn = false, sync_bn = false;
  int64_t die_at = -1;
  int die_rank = 1;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", k.c_str());
        std::exit(64);
      }
      return argv[++i];
    };
    if (k == "--out")
      a.out = next();
    else if (k == "--batch")
      a.batch = std::stoll(next());
    else if (k == "--epochs")
      a.epochs = std::stoll(next());
    else if (k == "--timeout-ms")
      a.timeout_ms = std::stoll(next());
    else if (k == "--bucket-bytes")
      a.bucket_bytes = std::stoll(next());
    else if (k == "--no-overlap")
      a.overlap = false;
    else if (k == "--bn")
      a.bn = true;
    else if (k == "--sync-bn")
      a.sync_bn = true;
    else if (k == "--die-at")
      a.die_at = std::stoll(next());
    else if (k == "--die-rank")
      a.die_rank = std::stoi(next());
    else {
      std::fprintf(stderr, "unknown argument %s\n", k.c_str());
      std::exit(64);
    }
  }
  return a;
}

// 3-16-16-3 with tanh; with `bn`, a batch-wide batch norm after the first layer, which then has no
// bias (as a convolution before a batch norm: the norm removes it, so its gradient is rounding
// noise, which Adam would turn into steps of the full learning rate).
struct NetImpl : torch::nn::Module {
  explicit NetImpl(bool bn) {
    l1 = register_module("l1", torch::nn::Linear(torch::nn::LinearOptions(3, 16).bias(!bn)));
    if (bn) norm = register_module("norm", teflow::sparse::SparseBatchNorm(16));
    l2 = register_module("l2", torch::nn::Linear(16, 16));
    l3 = register_module("l3", torch::nn::Linear(16, 3));
  }
  torch::Tensor forward(torch::Tensor x) {
    x = l1->forward(x);
    if (norm) x = norm->forward(x);
    return l3->forward(torch::tanh(l2->forward(torch::tanh(x))));
  }
  torch::nn::Linear l1{nullptr}, l2{nullptr}, l3{nullptr};
  teflow::sparse::SparseBatchNorm norm{nullptr};
};
TORCH_MODULE(Net);

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  torch::set_num_threads(1);
  try {
    const teflow::DistributedEnvironment env = teflow::ReadDistributedEnvironment(std::getenv);
    std::unique_ptr<teflow::ProcessGroup> group;
    if (env.distributed()) {
      teflow::ProcessGroup::Options o;
      o.timeout = std::chrono::milliseconds(args.timeout_ms);
      group = teflow::ProcessGroup::Join(env, o);
    }
    // Ranks start from different weights on purpose: the broadcast must make them rank 0's.
    torch::manual_seed(7 + env.rank);
    Net net(args.bn);
    if (group) teflow::BroadcastFromRankZero(net->parameters(), *group);
    // The data: the same on every rank.
    torch::manual_seed(11);
    const int64_t windows = 24;
    const torch::Tensor x = torch::randn({windows, 32, 3});
    const torch::Tensor y = torch::stack({torch::sin(x.select(2, 0)) + 0.5 * x.select(2, 1),
                                          x.select(2, 1) * x.select(2, 2),
                                          torch::cos(x.select(2, 2))},
                                         2);
    torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
    std::unique_ptr<teflow::GradientAverager> averager;
    if (group)
      averager = std::make_unique<teflow::GradientAverager>(
          net->parameters(), *group, args.bucket_bytes, args.overlap && !args.sync_bn);
    const int world = env.world_size;
    int64_t step = 0;
    for (int64_t epoch = 0; epoch < args.epochs; ++epoch) {
      std::vector<std::size_t> order(static_cast<std::size_t>(windows));
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::mt19937_64 rng(42u * 1000003u + static_cast<uint64_t>(epoch));
      std::shuffle(order.begin(), order.end(), rng);
      const int64_t steps = teflow::ShardedStepsPerEpoch(order.size(), args.batch, world);
      for (int64_t k = 0; k < steps; ++k, ++step) {
        if (env.rank == args.die_rank && step == args.die_at) std::raise(SIGKILL);
        if (group) group->MarkStep(step);
        const std::vector<std::size_t> mine =
            teflow::RankBatch(order, k, args.batch, env.rank, world);
        adam.zero_grad();
        if (averager) averager->BeginStep();
        torch::Tensor loss = torch::zeros({});
        if (args.bn) {  // one forward over the batch: every window has 32 points, so the MSE of the
                        // concatenation is the mean of the windows' MSEs
          std::vector<torch::Tensor> xs, ys;
          for (std::size_t s : mine) {
            xs.push_back(x[static_cast<int64_t>(s)]);
            ys.push_back(y[static_cast<int64_t>(s)]);
          }
          teflow::sparse::SyncBatchNormScope scope(args.sync_bn ? group.get() : nullptr);
          loss = torch::mse_loss(net->forward(torch::cat(xs)), torch::cat(ys));
        } else {
          for (std::size_t s : mine) {
            const int64_t i = static_cast<int64_t>(s);
            loss = loss + torch::mse_loss(net->forward(x[i]), y[i]);
          }
          loss = loss / static_cast<double>(mine.size());
        }
        loss.backward();
        if (averager) averager->FinishStep();
        torch::nn::utils::clip_grad_norm_(net->parameters(), 5.0);
        adam.step();
      }
    }
    std::ofstream out(args.out + "." + std::to_string(env.rank));
    char text[64];
    std::vector<torch::Tensor> state = net->parameters();
    for (const torch::Tensor& b : net->buffers()) state.push_back(b);
    for (const torch::Tensor& p : state) {
      const torch::Tensor v = p.detach().reshape({-1}).to(torch::kFloat64).contiguous();
      for (int64_t i = 0; i < v.numel(); ++i) {
        std::snprintf(text, sizeof text, "%.9g\n", v[i].item<double>());
        out << text;
      }
    }
    std::printf("rank %d of %d: %lld steps done\n", env.rank, world, static_cast<long long>(step));
    return 0;
  } catch (const teflow::DistributedError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
