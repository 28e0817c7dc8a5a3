#include "teflow/dist/process_group.hpp"

#include <cstdlib>
#include <exception>
#include <sstream>
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "teflow/core/log.hpp"

namespace teflow {

ProcessGroup::Pending::~Pending() = default;
ProcessGroup::~ProcessGroup() = default;

namespace {

std::string Seconds(std::chrono::milliseconds t) {
  std::ostringstream out;
  out << static_cast<double>(t.count()) / 1000.0 << " s";
  return out.str();
}

std::string StepKey(int rank) { return "teflow/step/" + std::to_string(rank); }

// The network device Gloo binds: GLOO_SOCKET_IFNAME when set (PyTorch's variable), loopback for a
// job whose rendezvous is on loopback, else the interface of this machine's hostname.
std::shared_ptr<::gloo::transport::Device> GlooDevice(const DistributedEnvironment& env) {
  if (const char* name = std::getenv("GLOO_SOCKET_IFNAME"); name != nullptr && *name != '\0') {
    return c10d::ProcessGroupGloo::createDeviceForInterface(name);
  }
  if (env.master_addr == "127.0.0.1" || env.master_addr == "localhost") {
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  }
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

class GlooGroup final : public ProcessGroup {
 public:
  GlooGroup(const DistributedEnvironment& env, const Options& options)
      : env_(env), options_(options) {
    const std::string where = env.store_file.empty()
                                  ? "the TCP store of rank 0 at " + env.master_addr + ":" +
                                        std::to_string(env.master_port)
                                  : "the file store " + env.store_file;
    try {
      if (env.store_file.empty()) {
        c10d::TCPStoreOptions o;
        o.port = static_cast<uint16_t>(env.master_port);
        o.isServer = env.rank == 0 && !env.launcher_hosts_store;
        o.numWorkers = env.world_size;
        o.waitWorkers = true;
        o.timeout = options.timeout;
        store_ = c10::make_intrusive<c10d::TCPStore>(env.master_addr, o);
      } else {
        store_ = c10::make_intrusive<c10d::FileStore>(env.store_file, env.world_size);
        store_->setTimeout(options.timeout);
      }
      auto o = c10d::ProcessGroupGloo::Options::create();
      o->timeout = options.timeout;
      o->devices.push_back(GlooDevice(env));
      group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, env.rank, env.world_size, o);
    } catch (const std::exception& e) {
      throw DistributedError(
          "rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size) +
          ": no rendezvous through " + where + " within " + Seconds(options.timeout) +
          " (are all ranks started, with the same MASTER_ADDR, MASTER_PORT and WORLD_SIZE?): " +
          FirstLine(e.what()));
    }
  }

  int rank() const override { return env_.rank; }
  int world_size() const override { return env_.world_size; }

  void Broadcast(std::vector<torch::Tensor>& tensors, int root) override {
    c10d::BroadcastOptions o;
    o.rootRank = root;
    o.timeout = options_.timeout;
    Run("broadcast", [&] { group_->broadcast(tensors, o)->wait(options_.timeout); });
  }

  void AllReduceSum(std::vector<torch::Tensor>& tensors) override {
    c10d::AllreduceOptions o;
    o.timeout = options_.timeout;
    Run("allreduce", [&] { group_->allreduce(tensors, o)->wait(options_.timeout); });
  }

  std::unique_ptr<Pending> AllReduceSumAsync(torch::Tensor tensor) override {
    auto pending = std::make_unique<AsyncAllReduce>(*this);
    pending->tensors = {std::move(tensor)};
    c10d::AllreduceOptions o;
    o.timeout = options_.timeout;
    Run("allreduce", [&] { pending->work = group_->allreduce(pending->tensors, o); });
    return pending;
  }

  void Barrier(std::chrono::milliseconds timeout) override {
    c10d::BarrierOptions o;
    o.timeout = timeout.count() > 0 ? timeout : options_.timeout;
    Run("barrier", [&] { group_->barrier(o)->wait(o.timeout); });
  }

  void MarkStep(int64_t step) override {
    const std::string text = std::to_string(step);
    Run("store write",
        [&] { store_->set(StepKey(env_.rank), std::vector<uint8_t>(text.begin(), text.end())); });
  }

  std::string DescribeLaggingRanks() override {
    std::vector<int64_t> steps(static_cast<std::size_t>(env_.world_size), -1);
    try {
      store_->setTimeout(std::chrono::seconds(2));
      for (int r = 0; r < env_.world_size; ++r) {
        if (!store_->check({StepKey(r)})) continue;
        const std::vector<uint8_t> v = store_->get(StepKey(r));
        steps[static_cast<std::size_t>(r)] = std::atoll(std::string(v.begin(), v.end()).c_str());
      }
    } catch (const std::exception&) {
      return env_.store_file.empty()
                 ? "rank 0, which hosts the store at " + env_.master_addr + ":" +
                       std::to_string(env_.master_port) + ", is unreachable (gone?)"
                 : "the file store " + env_.store_file + " is unreadable";
    }
    int64_t highest = -1;
    for (int64_t s : steps) highest = std::max(highest, s);
    std::string out;
    for (int r = 0; r < env_.world_size; ++r) {
      const int64_t s = steps[static_cast<std::size_t>(r)];
      if (s >= highest) continue;
      out += (out.empty() ? "" : ", ") + std::string("rank ") + std::to_string(r) +
             (s < 0 ? " (no step recorded)" : " (last step " + std::to_string(s) + ")");
    }
    return out;
  }

 private:
  struct AsyncAllReduce final : Pending {
    explicit AsyncAllReduce(GlooGroup& g) : group(g) {}
    void Wait() override {
      group.Run("allreduce", [&] { work->wait(group.options_.timeout); });
    }
    GlooGroup& group;
    std::vector<torch::Tensor> tensors;  // kept alive until the collective is done
    c10::intrusive_ptr<c10d::Work> work;
  };

  static std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

  template <class F>
  void Run(const char* what, F&& f) {
    try {
      f();
    } catch (const DistributedError&) {
      throw;
    } catch (const std::exception& e) {
      const std::string lagging = DescribeLaggingRanks();
      throw DistributedError("rank " + std::to_string(env_.rank) + " of " +
                             std::to_string(env_.world_size) + ": " + what + " failed (timeout " +
                             Seconds(options_.timeout) + ")" +
                             (lagging.empty() ? std::string() : "; lost or behind: " + lagging) +
                             ": " + FirstLine(e.what()));
    }
  }

  DistributedEnvironment env_;
  Options options_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group_;
};

}  // namespace

std::unique_ptr<ProcessGroup> ProcessGroup::Join(const DistributedEnvironment& env,
                                                 const Options& options) {
  if (env.world_size < 1 || env.rank < 0 || env.rank >= env.world_size) {
    throw DistributedError("ProcessGroup::Join: rank " + std::to_string(env.rank) +
                           " of world size " + std::to_string(env.world_size));
  }
  if (options.timeout.count() <= 0)
    throw DistributedError("ProcessGroup::Join: the timeout must be > 0 ms");
  return std::make_unique<GlooGroup>(env, options);
}

}  // namespace teflow
