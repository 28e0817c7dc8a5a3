// teflow/dist/local_launcher.hpp — `--nproc N`: start N ranks of this program on this machine, the
// way torchrun --standalone does, and wait for them.
//
// Each child is the same executable with the same arguments minus `--nproc N`, and the launch
// variables of teflow/dist/launch_environment.hpp: RANK = LOCAL_RANK = r, WORLD_SIZE =
// LOCAL_WORLD_SIZE = N, MASTER_ADDR = 127.0.0.1, MASTER_PORT = a free port (or the caller's
// MASTER_PORT), and TEFLOW_THREADS_PER_RANK = max(1, cores / N) so the ranks do not oversubscribe
// the cores. When a rank fails, the others get SIGTERM after `grace` (they normally stop on their
// own, naming the lost rank); the launcher returns the first non-zero exit status (128 + signal
// for a rank killed by a signal), 0 when all succeeded.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// `args` without the program name; `executable` is what to run (e.g. /proc/self/exe: the links
/// are resolved, so the ranks' argv[0] is the program's real path).
TEFLOW_API int LaunchLocalRanks(const std::string& executable,
                                const std::vector<std::string>& args,
                                int nproc,
                                std::chrono::seconds grace = std::chrono::seconds(30));

/// `args` with every "--nproc N" / "--nproc=N" removed; sets `nproc` to its value (0 when absent).
/// Throws DistributedError for a missing or non-positive value.
TEFLOW_API std::vector<std::string> StripNproc(const std::vector<std::string>& args, int& nproc);

/// A TCP port on 127.0.0.1 that was free a moment ago.
TEFLOW_API int FreeLoopbackPort();

}  // namespace teflow
