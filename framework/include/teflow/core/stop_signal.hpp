// teflow/core/stop_signal.hpp — stopping cleanly on SIGTERM or SIGINT (a scheduler preempting the
// job, Ctrl-C).
//
// After InstallStopHandlers(), the first SIGTERM or SIGINT only records itself; the long stages
// look at it where stopping loses nothing: the trainer after a step (it writes checkpoint.pt and
// says how to continue), the data and label stages between scenes, the evaluation between frames.
// They throw StopRequested, which the programs turn into exit status 128 + the signal's number. A
// second signal ends the process at once (the handler is reset by the first).
#pragma once

#include <string>

#include "teflow/core/error.hpp"
#include "teflow/core/export.hpp"

namespace teflow {

/// A stage stopped because a signal asked it to; what() says where and how to continue.
class TEFLOW_API StopRequested : public Error {
 public:
  StopRequested(int signal, const std::string& message);
  ~StopRequested() override;
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Installs the SIGTERM and SIGINT handlers for this process (idempotent).
TEFLOW_API void InstallStopHandlers();

/// The signal that asked to stop (SIGTERM, SIGINT), or 0.
TEFLOW_API int StopSignal();

/// "SIGTERM", "SIGINT", or "signal N".
TEFLOW_API std::string SignalName(int signal);

/// Throws StopRequested("<where>: stopped by SIGTERM; <how>") when a stop was asked for and no
/// StopCheckDeferral is alive on any thread.
TEFLOW_API void ThrowIfStopRequested(const std::string& where, const std::string& how);

/// While one lives, ThrowIfStopRequested does not throw: the trainer holds one over an epoch's
/// end (validation, checkpoint), so a stop there waits for the checkpoint instead of losing the
/// epoch.
class TEFLOW_API StopCheckDeferral {
 public:
  StopCheckDeferral();
  ~StopCheckDeferral();
  StopCheckDeferral(const StopCheckDeferral&) = delete;
  StopCheckDeferral& operator=(const StopCheckDeferral&) = delete;
};

/// Tests: records `signal` as if it had arrived (0 forgets a recorded one).
TEFLOW_API void SetStopSignalForTesting(int signal);

}  // namespace teflow
