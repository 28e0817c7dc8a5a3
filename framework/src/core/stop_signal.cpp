#include "teflow/core/stop_signal.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace teflow {
namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
std::atomic<int> g_deferrals{0};

extern "C" void RecordStopSignal(int signal) {
  g_stop_signal = signal;
  static const char kMessage[] =
      "\nteflow: stop requested; finishing the current step (a second signal ends at once)\n";
  const ssize_t ignored = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  (void)ignored;
}

}  // namespace

StopRequested::StopRequested(int signal, const std::string& message)
    : Error(message), signal_(signal) {}
StopRequested::~StopRequested() = default;

void InstallStopHandlers() {
  struct sigaction action {};
  action.sa_handler = RecordStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART | SA_RESETHAND;  // the second signal takes the default action
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

int StopSignal() { return static_cast<int>(g_stop_signal); }

std::string SignalName(int signal) {
  if (signal == SIGTERM) return "SIGTERM";
  if (signal == SIGINT) return "SIGINT";
  return "signal " + std::to_string(signal);
}

void ThrowIfStopRequested(const std::string& where, const std::string& how) {
  const int signal = StopSignal();
  if (signal == 0 || g_deferrals.load() > 0) return;
  throw StopRequested(signal, where + ": stopped by " + SignalName(signal) + "; " + how);
}

StopCheckDeferral::StopCheckDeferral() { ++g_deferrals; }
StopCheckDeferral::~StopCheckDeferral() { --g_deferrals; }

void SetStopSignalForTesting(int signal) { g_stop_signal = signal; }

}  // namespace teflow
