#include "teflow/dist/launch_environment.hpp"

#include <cerrno>
#include <cstdlib>

namespace teflow {

DistributedError::DistributedError(const std::string& message) : Error(message) {}
DistributedError::~DistributedError() = default;

namespace {

struct Family {
  const char* launcher;
  const char* rank;
  const char* world;
  const char* local_rank;
  const char* local_world;  // ranks on this machine (SLURM: the number of machines instead)
};

constexpr Family kFamilies[] = {
    {"torchrun", "RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE"},
    {"slurm", "SLURM_PROCID", "SLURM_NTASKS", "SLURM_LOCALID", "SLURM_NNODES"},
    {"openmpi",
     "OMPI_COMM_WORLD_RANK",
     "OMPI_COMM_WORLD_SIZE",
     "OMPI_COMM_WORLD_LOCAL_RANK",
     "OMPI_COMM_WORLD_LOCAL_SIZE"},
};

int ReadInt(const std::function<const char*(const char*)>& getenv,
            const char* name,
            int fallback,
            bool required,
            const std::string& launcher) {
  const char* text = getenv(name);
  if (text == nullptr || *text == '\0') {
    if (required)
      throw DistributedError(std::string(name) + " is not set, but the " + launcher +
                             " launch variables are: set it too");
    return fallback;
  }
  errno = 0;
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < -2147483647L || value > 2147483647L) {
    throw DistributedError(std::string(name) + "='" + text + "' is not an integer");
  }
  return static_cast<int>(value);
}

}  // namespace

DistributedEnvironment ReadDistributedEnvironment(
    const std::function<const char*(const char*)>& getenv) {
  DistributedEnvironment env;
  const Family* family = nullptr;
  for (const Family& f : kFamilies) {
    const char* rank = getenv(f.rank);
    if (rank != nullptr && *rank != '\0') {
      family = &f;
      break;
    }
  }
  if (const char* file = getenv("TEFLOW_STORE_FILE"); file != nullptr) env.store_file = file;
  if (const char* agent = getenv("TORCHELASTIC_USE_AGENT_STORE"); agent != nullptr) {
    env.launcher_hosts_store = std::string(agent) == "True" || std::string(agent) == "1";
  }
  if (family == nullptr) return env;
  env.launcher = family->launcher;
  env.rank = ReadInt(getenv, family->rank, 0, true, env.launcher);
  env.world_size = ReadInt(getenv, family->world, 1, true, env.launcher);
  env.local_rank = ReadInt(getenv, family->local_rank, env.rank, false, env.launcher);
  const int local_world = ReadInt(getenv, family->local_world, -1, false, env.launcher);
  if (env.world_size < 1) {
    throw DistributedError(std::string(family->world) + "=" + std::to_string(env.world_size) +
                           ": the world size must be >= 1");
  }
  if (env.rank < 0 || env.rank >= env.world_size) {
    throw DistributedError(std::string(family->rank) + "=" + std::to_string(env.rank) +
                           " is outside [0, " + std::to_string(env.world_size) + ") (" +
                           family->world + "=" + std::to_string(env.world_size) + ")");
  }
  if (env.local_rank < 0) {
    throw DistributedError(std::string(family->local_rank) + "=" + std::to_string(env.local_rank) +
                           ": must be >= 0");
  }
  env.master_port = ReadInt(getenv, "MASTER_PORT", 29500, false, env.launcher);
  if (env.master_port < 1 || env.master_port > 65535) {
    throw DistributedError("MASTER_PORT=" + std::to_string(env.master_port) +
                           " is outside 1..65535");
  }
  const char* addr = getenv("MASTER_ADDR");
  if (addr != nullptr && *addr != '\0') {
    env.master_addr = addr;
  } else if (env.store_file.empty()) {
    // One machine: every rank is local (the local world spans the job) and loopback is the host.
    const bool slurm = env.launcher == "slurm";
    const bool one_machine =
        slurm ? local_world == 1
              : (local_world < 0 ? env.launcher == "torchrun" : local_world == env.world_size);
    if (env.world_size > 1 && !one_machine) {
      throw DistributedError("MASTER_ADDR is not set: a job of " + std::to_string(env.world_size) +
                             " " + env.launcher +
                             " ranks on several machines needs the address of rank 0's machine (or "
                             "TEFLOW_STORE_FILE on a "
                             "shared file system)");
    }
  }
  return env;
}

}  // namespace teflow
