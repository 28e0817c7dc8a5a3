// teflow/dist/launch_environment.hpp — which process of a data-parallel job this is, read from the
// variables the usual launchers set (no c10d here: a plain description of the job).
//
//   torchrun, teflow --nproc: RANK, WORLD_SIZE, LOCAL_RANK; one machine when LOCAL_WORLD_SIZE
//     equals WORLD_SIZE or is unset.
//   SLURM (srun): SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID; one machine when SLURM_NNODES = 1.
//   Open MPI (mpirun): OMPI_COMM_WORLD_RANK, OMPI_COMM_WORLD_SIZE, OMPI_COMM_WORLD_LOCAL_RANK;
//     one machine when OMPI_COMM_WORLD_LOCAL_SIZE equals the size.
//
// The first family that has its rank variable set wins, in the order above; none set means
// one process (rank 0 of 1). The rendezvous is rank 0's TCP store at MASTER_ADDR:MASTER_PORT for
// every launcher (the job script exports them; MASTER_PORT defaults to 29500, torchrun's default;
// MASTER_ADDR to 127.0.0.1 for a job on one machine and is required otherwise).
// Under torchrun (--no-python) whose agent already serves the store
// (TORCHELASTIC_USE_AGENT_STORE=True) every rank connects to it. TEFLOW_STORE_FILE, when set,
// replaces the TCP rendezvous with a file every rank can reach (a shared file system).
#pragma once

#include <functional>
#include <string>

#include "teflow/core/error.hpp"
#include "teflow/core/export.hpp"

namespace teflow {

/// A failure of the distributed job: a bad launch variable, a rendezvous or collective that timed
/// out, a rank that is gone. The message names the variable or the rank and what was expected.
class TEFLOW_API DistributedError : public Error {
 public:
  explicit DistributedError(const std::string& message);
  ~DistributedError() override;
};

struct TEFLOW_API DistributedEnvironment {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::string store_file;             ///< TEFLOW_STORE_FILE: a FileStore instead of the TCP store
  bool launcher_hosts_store = false;  ///< TORCHELASTIC_USE_AGENT_STORE=True: torchrun's agent
                                      ///< serves MASTER_PORT, so rank 0 connects as a client too
  std::string launcher = "single";    ///< "single", "torchrun", "slurm" or "openmpi"
  bool distributed() const { return world_size > 1; }
};

/// Reads the table above through `getenv` (std::getenv in programs, a map in tests). Throws
/// DistributedError naming the variable for a value that is not an integer, a rank outside
/// [0, world size), a world size < 1, a port outside 1..65535, or a multi-machine job without
/// MASTER_ADDR.
TEFLOW_API DistributedEnvironment
ReadDistributedEnvironment(const std::function<const char*(const char*)>& getenv);

}  // namespace teflow
