// teflow/core/log.hpp — levelled logging to standard error.
//
//   TEFLOW_LOG(kInfo) << "loaded " << n << " plugins";
//
// Lines look like "[12:03:07 info ] loaded 3 plugins". The level comes from SetLogLevel (the
// `--log-level` flag of the apps) or the TEFLOW_LOG_LEVEL environment variable; default info.
#pragma once

#include <sstream>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kOff = 4 };

TEFLOW_API void SetLogLevel(LogLevel level);
TEFLOW_API LogLevel GetLogLevel();
/// Parse "debug" | "info" | "warn" | "error" | "off"; throws ConfigError naming the choices.
TEFLOW_API LogLevel ParseLogLevel(const std::string& text);
TEFLOW_API void WriteLogLine(LogLevel level, const std::string& message);

/// Accumulates one message and writes it when destroyed.
class TEFLOW_API LogLine {
 public:
  explicit LogLine(LogLevel level) : level_(level) {}
  ~LogLine();
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;
  template <class T>
  LogLine& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  LogLevel level_;
  std::ostringstream stream_;
};

}  // namespace teflow

#define TEFLOW_LOG(level)                                    \
  if (::teflow::LogLevel::level < ::teflow::GetLogLevel()) { \
  } else                                                     \
    ::teflow::LogLine(::teflow::LogLevel::level)
