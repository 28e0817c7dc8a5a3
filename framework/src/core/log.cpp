#include "teflow/core/log.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>

#include "teflow/core/error.hpp"

namespace teflow {
namespace {

LogLevel InitialLevel() {
  if (const char* env = std::getenv("TEFLOW_LOG_LEVEL")) {
    try {
      return ParseLogLevel(env);
    } catch (const ConfigError&) {
      std::fprintf(
          stderr, "teflow: ignoring TEFLOW_LOG_LEVEL=%s (use debug|info|warn|error|off)\n", env);
    }
  }
  return LogLevel::kInfo;
}

std::atomic<LogLevel>& Level() {
  static std::atomic<LogLevel> level{InitialLevel()};
  return level;
}

const char* LevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info ";
    case LogLevel::kWarn:
      return "warn ";
    case LogLevel::kError:
      return "error";
    case LogLevel::kOff:
      return "off  ";
  }
  return "?";
}

}  // namespace

void SetLogLevel(LogLevel level) { Level() = level; }
LogLevel GetLogLevel() { return Level(); }

LogLevel ParseLogLevel(const std::string& text) {
  if (text == "debug") return LogLevel::kDebug;
  if (text == "info") return LogLevel::kInfo;
  if (text == "warn" || text == "warning") return LogLevel::kWarn;
  if (text == "error") return LogLevel::kError;
  if (text == "off") return LogLevel::kOff;
  throw ConfigError("log level '" + text + "' is not one of: debug, info, warn, error, off");
}

void WriteLogLine(LogLevel level, const std::string& message) {
  if (level < GetLogLevel()) return;
  static std::mutex mutex;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm local{};
  localtime_r(&now, &local);
  char stamp[16];
  std::strftime(stamp, sizeof stamp, "%H:%M:%S", &local);
  std::lock_guard<std::mutex> lock(mutex);
  std::fprintf(stderr, "[%s %s] %s\n", stamp, LevelName(level), message.c_str());
  std::fflush(stderr);
}

LogLine::~LogLine() { WriteLogLine(level_, stream_.str()); }

}  // namespace teflow
