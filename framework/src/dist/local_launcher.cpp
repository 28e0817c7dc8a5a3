#include "teflow/dist/local_launcher.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include "teflow/core/log.hpp"
#include "teflow/dist/launch_environment.hpp"

extern char** environ;

namespace teflow {

std::vector<std::string> StripNproc(const std::vector<std::string>& args, int& nproc) {
  nproc = 0;
  std::vector<std::string> out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string value;
    if (args[i] == "--nproc") {
      if (i + 1 >= args.size())
        throw DistributedError("--nproc needs a number of ranks, e.g. --nproc 2");
      value = args[++i];
    } else if (args[i].rfind("--nproc=", 0) == 0) {
      value = args[i].substr(8);
    } else {
      out.push_back(args[i]);
      continue;
    }
    char* end = nullptr;
    const long n = std::strtol(value.c_str(), &end, 10);
    if (end == value.c_str() || *end != '\0' || n < 1 || n > 4096) {
      throw DistributedError("--nproc " + value + ": expected a number of ranks from 1 to 4096");
    }
    nproc = static_cast<int>(n);
  }
  return out;
}

int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0)
    throw DistributedError(std::string("no socket for a free port: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  ::close(fd);
  if (!ok)
    throw DistributedError(std::string("no free port on 127.0.0.1: ") + std::strerror(errno));
  return ntohs(a.sin_port);
}

namespace {

int ExitStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

int LaunchLocalRanks(const std::string& executable,
                     const std::vector<std::string>& args,
                     int nproc,
                     std::chrono::seconds grace) {
  if (nproc < 1) throw DistributedError("LaunchLocalRanks: nproc must be >= 1");
  // The ranks run the file itself, so that `ps` and the ranks' own argv[0] name the program
  // rather than a link such as /proc/self/exe.
  std::error_code resolve_error;
  const std::filesystem::path resolved = std::filesystem::canonical(executable, resolve_error);
  const std::string program = resolve_error ? executable : resolved.string();
  const char* port_env = std::getenv("MASTER_PORT");
  const std::string port =
      port_env != nullptr && *port_env != '\0' ? port_env : std::to_string(FreeLoopbackPort());
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string threads = std::to_string(std::max(1u, cores / static_cast<unsigned>(nproc)));
  const std::vector<std::string> ours = {"RANK",
                                         "LOCAL_RANK",
                                         "WORLD_SIZE",
                                         "LOCAL_WORLD_SIZE",
                                         "MASTER_ADDR",
                                         "MASTER_PORT",
                                         "TEFLOW_THREADS_PER_RANK"};
  std::vector<std::string> base;  // the caller's environment without the variables set here
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    if (std::find(ours.begin(), ours.end(), key) == ours.end()) base.push_back(kv);
  }
  std::vector<pid_t> pids;
  for (int r = 0; r < nproc; ++r) {
    std::vector<std::string> env = base;
    for (const std::string& kv : {"RANK=" + std::to_string(r),
                                  "LOCAL_RANK=" + std::to_string(r),
                                  "WORLD_SIZE=" + std::to_string(nproc),
                                  "LOCAL_WORLD_SIZE=" + std::to_string(nproc),
                                  std::string("MASTER_ADDR=127.0.0.1"),
                                  "MASTER_PORT=" + port,
                                  "TEFLOW_THREADS_PER_RANK=" + threads})
      env.push_back(kv);
    std::vector<char*> envp, argv;
    for (std::string& kv : env) envp.push_back(kv.data());
    envp.push_back(nullptr);
    std::vector<std::string> all = {program};
    all.insert(all.end(), args.begin(), args.end());
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, program.c_str(), nullptr, nullptr, argv.data(), envp.data());
    if (rc != 0) {
      for (pid_t p : pids) ::kill(p, SIGTERM);
      for (pid_t p : pids) ::waitpid(p, nullptr, 0);
      throw DistributedError("--nproc: cannot start rank " + std::to_string(r) + " (" + program +
                             "): " + std::strerror(rc));
    }
    pids.push_back(pid);
  }
  TEFLOW_LOG(kInfo) << "--nproc " << nproc << ": ranks 0.." << nproc - 1
                    << " started on 127.0.0.1:" << port << ", " << threads << " thread(s) each";
  int first_failure = 0;
  std::chrono::steady_clock::time_point failed_at{};
  std::vector<bool> running(pids.size(), true);
  for (std::size_t left = pids.size(); left > 0;) {
    bool reaped = false;
    for (std::size_t r = 0; r < pids.size(); ++r) {
      if (!running[r]) continue;
      int status = 0;
      const pid_t done = ::waitpid(pids[r], &status, WNOHANG);
      if (done != pids[r]) continue;
      running[r] = false;
      --left;
      reaped = true;
      const int code = ExitStatus(status);
      if (code != 0 && first_failure == 0) {
        first_failure = code;
        failed_at = std::chrono::steady_clock::now();
        TEFLOW_LOG(kError) << "--nproc: rank " << r << " exited with status " << code
                           << "; waiting up to " << grace.count() << " s for the others to stop";
      }
    }
    if (first_failure != 0 && left > 0 && std::chrono::steady_clock::now() - failed_at > grace) {
      for (std::size_t r = 0; r < pids.size(); ++r)
        if (running[r]) ::kill(pids[r], SIGTERM);
      failed_at = std::chrono::steady_clock::now() + std::chrono::hours(24);  // signal once
    }
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return first_failure;
}

}  // namespace teflow
