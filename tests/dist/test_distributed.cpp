// Data-parallel training on c10d/Gloo, on loopback only: the launch variables of each launcher,
// the per-rank batches, two ranks against one process on the global batch (TCP store and file
// store, with and without bucketing and overlap), and a killed rank reported by name.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "teflow/core/files.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/dist/launch_environment.hpp"
#include "teflow/dist/local_launcher.hpp"
#include "teflow/dist/process_group.hpp"
#include "teflow/dist/shard.hpp"
#include "teflow/nn/sparse_batch_norm.hpp"
#include "teflow/nn/sync_batch_norm.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

std::function<const char*(const char*)> Env(const std::map<std::string, std::string>& vars) {
  return [vars](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

std::string ErrorOf(const std::map<std::string, std::string>& vars) {
  try {
    ReadDistributedEnvironment(Env(vars));
  } catch (const DistributedError& e) {
    return e.what();
  }
  return "";
}

TEST(LaunchEnvironment, NoVariablesIsOneProcess) {
  const DistributedEnvironment e = ReadDistributedEnvironment(Env({}));
  EXPECT_EQ(e.rank, 0);
  EXPECT_EQ(e.world_size, 1);
  EXPECT_FALSE(e.distributed());
  EXPECT_EQ(e.launcher, "single");
}

TEST(LaunchEnvironment, ReadsTorchrunSlurmAndOpenMpiVariables) {
  DistributedEnvironment e = ReadDistributedEnvironment(Env({{"RANK", "3"},
                                                             {"WORLD_SIZE", "8"},
                                                             {"LOCAL_RANK", "1"},
                                                             {"MASTER_ADDR", "10.0.0.5"},
                                                             {"MASTER_PORT", "29511"}}));
  EXPECT_EQ(e.launcher, "torchrun");
  EXPECT_EQ(e.rank, 3);
  EXPECT_EQ(e.world_size, 8);
  EXPECT_EQ(e.local_rank, 1);
  EXPECT_EQ(e.master_addr, "10.0.0.5");
  EXPECT_EQ(e.master_port, 29511);
  e = ReadDistributedEnvironment(Env({{"SLURM_PROCID", "5"},
                                      {"SLURM_NTASKS", "6"},
                                      {"SLURM_LOCALID", "2"},
                                      {"SLURM_NNODES", "3"},
                                      {"MASTER_ADDR", "node01"}}));
  EXPECT_EQ(e.launcher, "slurm");
  EXPECT_EQ(e.rank, 5);
  EXPECT_EQ(e.world_size, 6);
  EXPECT_EQ(e.local_rank, 2);
  EXPECT_EQ(e.master_addr, "node01");
  EXPECT_EQ(e.master_port, 29500);  // torchrun's default
  e = ReadDistributedEnvironment(Env({{"OMPI_COMM_WORLD_RANK", "1"},
                                      {"OMPI_COMM_WORLD_SIZE", "2"},
                                      {"OMPI_COMM_WORLD_LOCAL_RANK", "1"},
                                      {"OMPI_COMM_WORLD_LOCAL_SIZE", "2"}}));
  EXPECT_EQ(e.launcher, "openmpi");
  EXPECT_EQ(e.rank, 1);
  EXPECT_EQ(e.master_addr, "127.0.0.1");  // one machine: loopback
  EXPECT_FALSE(e.launcher_hosts_store);
  e = ReadDistributedEnvironment(
      Env({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"TORCHELASTIC_USE_AGENT_STORE", "True"}}));
  EXPECT_TRUE(e.launcher_hosts_store);  // torchrun's agent serves the store: rank 0 must not
  // The first family in the table wins.
  e = ReadDistributedEnvironment(
      Env({{"RANK", "0"}, {"WORLD_SIZE", "1"}, {"SLURM_PROCID", "4"}, {"SLURM_NTASKS", "9"}}));
  EXPECT_EQ(e.launcher, "torchrun");
  EXPECT_EQ(e.world_size, 1);
}

TEST(LaunchEnvironment, BadValuesNameTheVariable) {
  EXPECT_NE(ErrorOf({{"RANK", "two"}, {"WORLD_SIZE", "2"}}).find("RANK='two' is not an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "2"}, {"WORLD_SIZE", "2"}}).find("RANK=2 is outside [0, 2)"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}}).find("WORLD_SIZE is not set"), std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}, {"WORLD_SIZE", "0"}})
                .find("WORLD_SIZE=0: the world size must be >= 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "70000"}})
                .find("MASTER_PORT=70000 is outside 1..65535"),
            std::string::npos);
  // Several machines and no address of rank 0's.
  EXPECT_NE(ErrorOf({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "4"}, {"SLURM_NNODES", "2"}})
                .find("MASTER_ADDR is not set"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}, {"WORLD_SIZE", "4"}, {"LOCAL_WORLD_SIZE", "2"}})
                .find("MASTER_ADDR is not set"),
            std::string::npos);
  EXPECT_EQ(ErrorOf({{"SLURM_PROCID", "0"},
                     {"SLURM_NTASKS", "4"},
                     {"SLURM_NNODES", "2"},
                     {"TEFLOW_STORE_FILE", "/shared/s"}}),
            "");
}

TEST(Shard, RanksTakeDisjointSlicesOfEachGlobalBatch) {
  std::vector<std::size_t> order(10);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = 100 + i;
  EXPECT_EQ(ShardedStepsPerEpoch(10, 2, 2), 3);  // ceil(10 / 4)
  EXPECT_EQ(RankBatch(order, 0, 2, 0, 2), (std::vector<std::size_t>{100, 101}));
  EXPECT_EQ(RankBatch(order, 0, 2, 1, 2), (std::vector<std::size_t>{102, 103}));
  EXPECT_EQ(RankBatch(order, 1, 2, 1, 2), (std::vector<std::size_t>{106, 107}));
  // The last global batch wraps around so both ranks have two samples.
  EXPECT_EQ(RankBatch(order, 2, 2, 0, 2), (std::vector<std::size_t>{108, 109}));
  EXPECT_EQ(RankBatch(order, 2, 2, 1, 2), (std::vector<std::size_t>{100, 101}));
  // Over an epoch every sample is seen, and within a step no sample twice.
  std::multiset<std::size_t> seen;
  for (int64_t k = 0; k < 3; ++k) {
    std::set<std::size_t> step;
    for (int r = 0; r < 2; ++r)
      for (std::size_t s : RankBatch(order, k, 2, r, 2)) {
        seen.insert(s);
        step.insert(s);
      }
    EXPECT_EQ(step.size(), 4u);
  }
  for (std::size_t s : order) EXPECT_GE(seen.count(s), 1u) << s;
  // One process: the plain batches, the last one short.
  EXPECT_EQ(ShardedStepsPerEpoch(10, 4, 1), 3);
  EXPECT_EQ(RankBatch(order, 2, 4, 0, 1), (std::vector<std::size_t>{108, 109}));
  EXPECT_THROW(RankBatch(order, 3, 2, 0, 2), DistributedError);
  EXPECT_THROW(RankBatch(order, 0, 2, 2, 2), DistributedError);
}

// Scenes shared out once for a stage (labels): the costliest first, each to the least-loaded rank.
TEST(Shard, ShareByCostGivesTheCostliestJobToTheLeastLoadedRank) {
  // By hand: 5->r0 (5,0), 3->r1 (5,3), 3->r1 (5,6), 2->r0 (7,6), 2->r1 (7,8), 1->r0 (8,8).
  EXPECT_EQ(ShareByCost({5, 3, 3, 2, 2, 1}, 2), (std::vector<int>{0, 1, 1, 0, 1, 0}));
  EXPECT_EQ(ShareByCost({1, 8, 1}, 2),
            (std::vector<int>{1, 0, 1}));  // the long scene alone on rank 0
  EXPECT_EQ(ShareByCost({4, 4}, 1), (std::vector<int>{0, 0}));
  EXPECT_EQ(ShareByCost({1, 1}, 3), (std::vector<int>{0, 1}));  // rank 2 idle
  EXPECT_TRUE(ShareByCost({}, 2).empty());
  EXPECT_THROW(ShareByCost({1, -1}, 2), DistributedError);
  EXPECT_THROW(ShareByCost({1}, 0), DistributedError);
}

// ---- real processes on loopback

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("teflow-dist-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<double> ReadParameters(const fs::path& file) {
  std::ifstream in(file);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

double MaxAbsDifference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.empty()) return INFINITY;
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

struct Job {
  int rc0 = -1, rc1 = -1;
  double seconds = 0;
  std::string log0, log1;
};

// Starts ranks 0 and 1 of a 2-rank job with `vars` (e.g. MASTER_PORT or TEFLOW_STORE_FILE) and
// waits for both.
Job RunTwoRanks(const fs::path& dir, const std::string& vars, const std::string& args) {
  const std::string worker = TEFLOW_DIST_WORKER;
  const std::string common = "WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 " + vars + " " + worker +
                             " --out " + (dir / "p").string() + " " + args;
  const std::string script = "RANK=1 LOCAL_RANK=1 " + common + " > " + (dir / "log1").string() +
                             " 2>&1 & pid=$!; RANK=0 LOCAL_RANK=0 " + common + " > " +
                             (dir / "log0").string() + " 2>&1; echo $? > " +
                             (dir / "rc0").string() + "; wait $pid; echo $? > " +
                             (dir / "rc1").string();
  const auto start = std::chrono::steady_clock::now();
  const int shell = std::system(("sh -c '" + script + "'").c_str());
  Job j;
  j.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(shell, 0);
  j.rc0 = std::atoi(ReadFileText((dir / "rc0").string()).c_str());
  j.rc1 = std::atoi(ReadFileText((dir / "rc1").string()).c_str());
  j.log0 = ReadFileText((dir / "log0").string());
  j.log1 = ReadFileText((dir / "log1").string());
  return j;
}

std::vector<double> OneProcess(const fs::path& dir, int64_t batch, const std::string& args = "") {
  const std::string command = std::string(TEFLOW_DIST_WORKER) + " --out " +
                              (dir / "single").string() + " --batch " + std::to_string(batch) +
                              " " + args + " > " + (dir / "single.log").string() + " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << ReadFileText((dir / "single.log").string());
  return ReadParameters(dir / "single.0");
}

TEST(DataParallel, TwoRanksEndWhereOneProcessOnTheGlobalBatchEnds) {
  const fs::path dir = TempDir("equal");
  const std::vector<double> single = OneProcess(dir, 4);
  ASSERT_EQ(single.size(), 3u * 16 + 16 + 16 * 16 + 16 + 16 * 3 + 3);
  // The default (25 MiB buckets: one here, overlapped), one bucket per parameter, and no overlap.
  for (const std::string args :
       {"--batch 2", "--batch 2 --bucket-bytes 0", "--batch 2 --no-overlap"}) {
    const Job j = RunTwoRanks(dir, "MASTER_PORT=" + std::to_string(FreeLoopbackPort()), args);
    ASSERT_EQ(j.rc0, 0) << args << "\n" << j.log0;
    ASSERT_EQ(j.rc1, 0) << args << "\n" << j.log1;
    EXPECT_NE(j.log0.find("rank 0 of 2: 18 steps done"), std::string::npos)
        << j.log0;  // 3 epochs x 24 / 4
    const std::vector<double> r0 = ReadParameters(dir / "p.0"), r1 = ReadParameters(dir / "p.1");
    EXPECT_EQ(MaxAbsDifference(r0, r1), 0.0)
        << args << ": the ranks must hold identical parameters";
    EXPECT_LE(MaxAbsDifference(r0, single), 1e-5) << args;
  }
  // A different global batch ends elsewhere: the comparison above can fail.
  EXPECT_GT(MaxAbsDifference(OneProcess(dir, 2), single), 1e-3);
  if (!HasFailure()) fs::remove_all(dir);
}

// The synchronised batch norm on a group of one rank is LibTorch's training-mode BatchNorm1d:
// output, the gradients of input, weight and bias, and the running statistics. One site: the
// running statistics normalise and stay (as SparseBatchNorm without a group); no site: empty.
TEST(SyncBatchNorm, OnOneRankItIsLibTorchsBatchNorm) {
  const fs::path dir = TempDir("syncbn1");
  DistributedEnvironment env;
  env.store_file = (dir / "store").string();
  const std::unique_ptr<ProcessGroup> group = ProcessGroup::Join(env, ProcessGroup::Options{});
  torch::manual_seed(3);
  torch::nn::BatchNorm1d reference(torch::nn::BatchNorm1dOptions(5).momentum(0.2));
  torch::nn::BatchNorm1d synced(torch::nn::BatchNorm1dOptions(5).momentum(0.2));
  {
    torch::NoGradGuard no_grad;
    for (torch::nn::BatchNorm1d* bn : {&reference, &synced}) {
      (*bn)->weight.copy_(torch::linspace(0.5, 1.5, 5));
      (*bn)->bias.copy_(torch::linspace(-1, 1, 5));
    }
  }
  const torch::Tensor x = torch::randn({37, 5}) * 3 + 2, r = torch::randn({37, 5});
  const torch::Tensor xa = x.clone().requires_grad_(true), xb = x.clone().requires_grad_(true);
  const torch::Tensor ya = reference->forward(xa),
                      yb = sparse::SyncBatchNormTrain(xb, *synced, *group);
  EXPECT_TRUE(torch::allclose(ya, yb, 1e-5, 1e-5));
  (ya * r).sum().backward();
  (yb * r).sum().backward();
  EXPECT_TRUE(torch::allclose(xa.grad(), xb.grad(), 1e-5, 1e-5))
      << (xa.grad() - xb.grad()).abs().max();
  EXPECT_TRUE(torch::allclose(reference->weight.grad(), synced->weight.grad(), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(reference->bias.grad(), synced->bias.grad(), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(reference->running_mean, synced->running_mean, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(
      reference->running_var, synced->running_var, 1e-6, 1e-6));  // unbiased, as LibTorch's
  EXPECT_EQ(synced->num_batches_tracked.item<int64_t>(), 1);
  // The gradient with respect to the input sums to zero per channel (the mean is subtracted).
  EXPECT_LT(xb.grad().sum(0).abs().max().item<double>(), 1e-4);
  const torch::Tensor mean = synced->running_mean.clone();
  const torch::Tensor one = sparse::SyncBatchNormTrain(torch::ones({1, 5}), *synced, *group);
  EXPECT_TRUE(torch::equal(synced->running_mean, mean));
  EXPECT_TRUE(torch::allclose(
      one,
      (torch::ones({1, 5}) - mean) / (synced->running_var + 1e-5).sqrt() * synced->weight +
          synced->bias,
      1e-5,
      1e-5));
  EXPECT_EQ(sparse::SyncBatchNormTrain(torch::zeros({0, 5}), *synced, *group).size(0), 0);
  // Inside a scope a batch-wide SparseBatchNorm synchronises (its running statistics move like the
  // reference's); a per-window one trains on its own statistics, and outside a scope neither does.
  sparse::SparseBatchNorm wide(5), window(5, 1e-5, 0.1, /*per_window=*/true);
  EXPECT_EQ(sparse::SyncBatchNormGroup(), nullptr);
  {
    sparse::SyncBatchNormScope scope(group.get());
    EXPECT_EQ(sparse::SyncBatchNormGroup(), group.get());
    {
      sparse::SyncBatchNormScope inner(nullptr);
      EXPECT_EQ(sparse::SyncBatchNormGroup(), nullptr);
    }
    EXPECT_EQ(sparse::SyncBatchNormGroup(), group.get());
    wide->forward(x);
    window->forward(x);
  }
  EXPECT_EQ(sparse::SyncBatchNormGroup(), nullptr);
  EXPECT_TRUE(torch::allclose(wide->bn->running_mean, window->bn->running_mean, 1e-6, 1e-6));
  EXPECT_TRUE(window->per_window());
  EXPECT_FALSE(wide->per_window());
  if (!HasFailure()) fs::remove_all(dir);
}

// A batch norm over the batch: each rank's statistics are those of its half of the global batch,
// so two ranks end elsewhere than one process; synchronised, they end where it ends, running
// statistics included (the last 16 + 16 + 1 values: running mean, running var, batches tracked).
TEST(DataParallel, SyncBatchNormMakesTwoRanksOneProcessOnTheGlobalBatch) {
  const fs::path dir = TempDir("syncbn");
  const std::vector<double> single = OneProcess(dir, 4, "--bn");
  ASSERT_EQ(single.size(), 3u * 16 + 2 * 16 + 16 * 16 + 16 + 16 * 3 + 3 + 2 * 16 + 1)
      << ReadFileText((dir / "single.log").string());
  EXPECT_EQ(single.back(), 18.0);  // batches tracked: one per step
  const Job synced = RunTwoRanks(
      dir, "MASTER_PORT=" + std::to_string(FreeLoopbackPort()), "--batch 2 --bn --sync-bn");
  ASSERT_EQ(synced.rc0, 0) << synced.log0;
  ASSERT_EQ(synced.rc1, 0) << synced.log1;
  const std::vector<double> s0 = ReadParameters(dir / "p.0"), s1 = ReadParameters(dir / "p.1");
  EXPECT_EQ(MaxAbsDifference(s0, s1), 0.0)
      << "the ranks must hold identical parameters and statistics";
  EXPECT_LE(MaxAbsDifference(s0, single), 1e-5);
  const Job local =
      RunTwoRanks(dir, "MASTER_PORT=" + std::to_string(FreeLoopbackPort()), "--batch 2 --bn");
  ASSERT_EQ(local.rc0, 0) << local.log0;
  ASSERT_EQ(local.rc1, 0) << local.log1;
  const std::vector<double> l0 = ReadParameters(dir / "p.0"), l1 = ReadParameters(dir / "p.1");
  EXPECT_GT(MaxAbsDifference(l0, single), 1e-4)
      << "per-rank statistics must differ from the global batch's";
  EXPECT_GT(MaxAbsDifference(l0, l1), 0.0) << "each rank's running statistics are its own";
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(DataParallel, FileStoreRendezvousGivesTheSameResult) {
  const fs::path dir = TempDir("file");
  const std::vector<double> single = OneProcess(dir, 4);
  const Job j = RunTwoRanks(dir, "TEFLOW_STORE_FILE=" + (dir / "store").string(), "--batch 2");
  ASSERT_EQ(j.rc0, 0) << j.log0;
  ASSERT_EQ(j.rc1, 0) << j.log1;
  EXPECT_LE(MaxAbsDifference(ReadParameters(dir / "p.0"), single), 1e-5);
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(DataParallel, AKilledRankIsNamedByTheSurvivorWithinTheTimeout) {
  const fs::path dir = TempDir("kill");
  const Job j = RunTwoRanks(dir,
                            "MASTER_PORT=" + std::to_string(FreeLoopbackPort()),
                            "--batch 2 --timeout-ms 5000 --die-at 3 --die-rank 1");
  EXPECT_EQ(j.rc0, 2) << j.log0;  // the worker's exit code for a DistributedError
  EXPECT_NE(j.rc1, 0);
  EXPECT_NE(j.log0.find("error: rank 0 of 2: "), std::string::npos) << j.log0;
  EXPECT_NE(j.log0.find("lost or behind: rank 1 (last step 2)"), std::string::npos) << j.log0;
  EXPECT_LT(j.seconds, 5.0 + 15.0) << j.log0;  // the timeout plus start-up, never a hang
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(DataParallel, WhenRankZeroDiesTheOthersSayItsStoreIsGone) {
  const fs::path dir = TempDir("kill0");
  const Job j = RunTwoRanks(dir,
                            "MASTER_PORT=" + std::to_string(FreeLoopbackPort()),
                            "--batch 2 --timeout-ms 5000 --die-at 3 --die-rank 0");
  EXPECT_EQ(j.rc1, 2) << j.log1;
  EXPECT_NE(j.log1.find("error: rank 1 of 2: "), std::string::npos) << j.log1;
  EXPECT_NE(j.log1.find("rank 0, which hosts the store at 127.0.0.1:"), std::string::npos)
      << j.log1;
  EXPECT_LT(j.seconds, 5.0 + 15.0) << j.log1;
  if (!HasFailure()) fs::remove_all(dir);
}

// `teflow label --nproc 2`: the scenes are shared out, each labelled once by one rank into the one
// cache folder, and the labels equal those of one process labelling every scene (with 2 threads
// against the ranks' 1 each, so thread-count dependence would show).
struct Command {
  int code = -1;
  std::string output;
};

Command Shell(const std::string& command, const fs::path& log) {
  Command c;
  const int status = std::system((command + " > " + log.string() + " 2>&1").c_str());
  c.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.output = ReadFileText(log.string());
  return c;
}

fs::path OnlyLabelFolder(const fs::path& cache) {
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(cache))
    if (e.path().filename().string().rfind("labels-", 0) == 0) found.push_back(e.path());
  EXPECT_EQ(found.size(), 1u) << cache;
  return found.empty() ? cache : found.front();
}

TEST(DataParallel, TwoRanksLabelTheScenesOneProcessLabels) {
  const fs::path dir = TempDir("labels");
  const std::string label = std::string(TEFLOW_TOOL_BINARY) + " label " + TEFLOW_SOURCE_DIR +
                            "/experiments/ablate_pool.yaml --profile smoke --set "
                            "data.source=synth:cpu --set data.train_scenes=3 "
                            "--set data.cache_dir=";
  const Command one =
      Shell(label + (dir / "one").string() + " --set runtime.threads=2", dir / "one.log");
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_NE(one.output.find("3 scene(s) labelled, 0 from cache"), std::string::npos) << one.output;
  const Command two = Shell(label + (dir / "two").string() + " --nproc 2", dir / "two.log");
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_NE(two.output.find("3 scene(s) labelled by 2 ranks ("), std::string::npos) << two.output;
  EXPECT_EQ(two.output.find("data-parallel: rank 1 of 2"), std::string::npos)
      << "rank 1 logs warnings only\n"
      << two.output;
  // Every scene's line in rank 0's report, once.
  for (const char* scene : {"\n  scene-0: ", "\n  scene-1: ", "\n  scene-2: "}) {
    const std::size_t at = two.output.find(scene);
    EXPECT_NE(at, std::string::npos) << scene << " in\n" << two.output;
    EXPECT_EQ(two.output.find(scene, at + 1), std::string::npos) << scene << " twice in\n"
                                                                 << two.output;
  }
  const fs::path labels_one = OnlyLabelFolder(dir / "one"),
                 labels_two = OnlyLabelFolder(dir / "two");
  int scenes = 0;
  int64_t dynamic = 0, clustered = 0;
  for (const auto& e : fs::directory_iterator(labels_one)) {
    if (e.path().extension() != ".h5") continue;
    const std::string name = e.path().filename().string();
    ASSERT_TRUE(fs::exists(labels_two / name)) << name << " not labelled by the 2 ranks";
    std::vector<std::string> keys;  // the sidecar's frame groups are the scene's
    for (const auto& s : fs::recursive_directory_iterator(dir / "one"))
      if (s.path().filename() == name && s.path().parent_path().filename() == "train")
        keys = H5Scene(s.path().string()).frame_keys();
    ASSERT_FALSE(keys.empty()) << "scene file of " << name;
    const auto a = ReadH5Labels(e.path().string(), keys),
               b = ReadH5Labels((labels_two / name).string(), keys);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t f = 0; f < a.size(); ++f) {
      ASSERT_EQ(a[f].size(), b[f].size()) << name << " frame " << f;
      for (const auto& [key, value] : a[f]) {
        ASSERT_TRUE(b[f].count(key)) << name << " frame " << f << " " << key;
        EXPECT_TRUE(torch::equal(value, b[f].at(key))) << name << " frame " << f << " " << key;
        if (key == "dufo") dynamic += value.sum().item<int64_t>();
        if (key == "dufocluster") clustered += (value > 0).sum().item<int64_t>();
      }
    }
    ++scenes;
  }
  EXPECT_EQ(scenes, 3);
  EXPECT_GT(dynamic, 0) << "no dynamic label to compare";
  EXPECT_GT(clustered, 0) << "no cluster label to compare";
  // Again on 2 ranks: everything from the cache.
  const Command again = Shell(label + (dir / "two").string() + " --nproc 2", dir / "again.log");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("0 scene(s) labelled by 2 ranks (0 by rank 0), 3 from cache"),
            std::string::npos)
      << again.output;
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace teflow
