// data_parallel.hpp — joining a data-parallel job, shared by teflow-run and `teflow label`:
//   --nproc N                  this process starts N ranks of the same command and waits for them
//                              (teflow/dist/local_launcher.hpp)
//   launch variables           a rank started by --nproc, torchrun, srun or mpirun joins the job
//                              (teflow/dist/launch_environment.hpp)
//   TEFLOW_DIST_TIMEOUT_S      the collective timeout in seconds (default 60)
//   TEFLOW_THREADS_PER_RANK    the threads of a rank when the command asks for all cores (set by
//                              --nproc to cores / N)
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "teflow/core/log.hpp"
#include "teflow/dist/launch_environment.hpp"
#include "teflow/dist/local_launcher.hpp"
#include "teflow/dist/process_group.hpp"

namespace teflow_apps {

/// `args` (without the program name) minus --nproc N, and the launch variables; `nproc` > 1 means
/// this process is the launcher. Throws DistributedError for a bad --nproc or for --nproc inside a
/// job a launcher started.
inline std::vector<std::string> ReadLaunch(const std::vector<std::string>& args,
                                           int& nproc,
                                           teflow::DistributedEnvironment& env) {
  std::vector<std::string> rest = teflow::StripNproc(args, nproc);
  env = teflow::ReadDistributedEnvironment(std::getenv);
  if (nproc > 1 && env.distributed()) {
    throw teflow::DistributedError("--nproc " + std::to_string(nproc) +
                                   " inside a job that a launcher started (" + env.launcher +
                                   ", world size " + std::to_string(env.world_size) +
                                   "): give one or the other");
  }
  return rest;
}

/// The threads to ask for: `requested` when > 0, else TEFLOW_THREADS_PER_RANK when set, else 0
/// (all cores).
inline int64_t ThreadsForThisRank(int64_t requested) {
  const char* per_rank = std::getenv("TEFLOW_THREADS_PER_RANK");
  if (requested == 0 && per_rank != nullptr) return std::max(1, std::atoi(per_rank));
  return requested;
}

/// The job's process group when the launch variables describe one (nullptr otherwise), with the
/// timeout of TEFLOW_DIST_TIMEOUT_S; logs the rank and the rendezvous.
inline std::unique_ptr<teflow::ProcessGroup> JoinLaunchedJob(
    const teflow::DistributedEnvironment& env) {
  if (!env.distributed()) return nullptr;
  teflow::ProcessGroup::Options o;
  if (const char* seconds = std::getenv("TEFLOW_DIST_TIMEOUT_S");
      seconds != nullptr && std::atof(seconds) > 0) {
    o.timeout = std::chrono::milliseconds(static_cast<long long>(std::atof(seconds) * 1000));
  }
  std::unique_ptr<teflow::ProcessGroup> group = teflow::ProcessGroup::Join(env, o);
  TEFLOW_LOG(kInfo) << "data-parallel: rank " << env.rank << " of " << env.world_size << " ("
                    << env.launcher << " variables), rendezvous "
                    << (env.store_file.empty()
                            ? env.master_addr + ":" + std::to_string(env.master_port)
                            : env.store_file)
                    << ", collective timeout " << o.timeout.count() / 1000.0 << " s";
  return group;
}

/// Ranks other than 0 log warnings and errors only (rank 0 reports).
inline void QuietOtherRanks(const teflow::DistributedEnvironment& env, teflow::LogLevel wanted) {
  teflow::SetLogLevel(env.rank > 0 && wanted < teflow::LogLevel::kWarn ? teflow::LogLevel::kWarn
                                                                       : wanted);
}

}  // namespace teflow_apps
