#include "teflow/core/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace teflow {

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long total = static_cast<long>(std::llround(seconds));
  const long h = total / 3600, m = (total / 60) % 60, s = total % 60;
  char buffer[32];
  if (h > 0) {
    std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", h, m, s);
  } else {
    std::snprintf(buffer, sizeof buffer, "%02ld:%02ld", m, s);
  }
  return buffer;
}

ProgressBar::ProgressBar(std::string label, long total)
    : ProgressBar(std::move(label), total, Options{}) {}

ProgressBar::ProgressBar(std::string label, long total, Options options)
    : label_(std::move(label)), total_(total), options_(std::move(options)) {
  interactive_ =
      options_.stream != nullptr &&
      (options_.interactive < 0 ? isatty(fileno(options_.stream)) != 0 : options_.interactive > 0);
  start_ = options_.now();
  last_plain_ = start_;
  if (interactive_) Draw(Line::kProgress);
}

ProgressBar::~ProgressBar() {
  if (finished_) return;
  finished_ = true;
  Draw(Line::kStopped);
}

std::string ProgressBar::PlainLine() const {
  const double elapsed = std::chrono::duration<double>(options_.now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  const double remaining =
      rate > 0 && total_ > 0 ? static_cast<double>(total_ - done_) / rate : -1.0;
  char buffer[256];
  if (total_ > 0) {
    const double percent = 100.0 * static_cast<double>(done_) / static_cast<double>(total_);
    std::snprintf(buffer,
                  sizeof buffer,
                  "%s: %ld/%ld (%.0f%%) %.2f it/s, elapsed %s, ETA %s",
                  label_.c_str(),
                  done_,
                  total_,
                  percent,
                  rate,
                  FormatDuration(elapsed).c_str(),
                  done_ >= total_ ? "00:00" : FormatDuration(remaining).c_str());
  } else {
    std::snprintf(buffer,
                  sizeof buffer,
                  "%s: %ld %.2f it/s, elapsed %s",
                  label_.c_str(),
                  done_,
                  rate,
                  FormatDuration(elapsed).c_str());
  }
  std::string line = buffer;
  if (!postfix_.empty()) line += ", " + postfix_;
  return line;
}

void ProgressBar::Advance(long steps, const std::string& postfix) {
  if (finished_) return;
  done_ += steps;
  if (!postfix.empty()) postfix_ = postfix;
  if (interactive_) {
    Draw(Line::kProgress);
    return;
  }
  const auto now = options_.now();
  if (std::chrono::duration<double>(now - last_plain_).count() >= options_.plain_interval_s) {
    last_plain_ = now;
    Draw(Line::kProgress);
  }
}

void ProgressBar::Finish() {
  if (finished_) return;
  finished_ = true;
  Draw(Line::kDone);
}

void ProgressBar::Draw(Line line) {
  if (options_.stream == nullptr) return;
  const bool final_line = line != Line::kProgress;
  if (!interactive_) {
    std::fprintf(options_.stream,
                 "%s%s\n",
                 PlainLine().c_str(),
                 line == Line::kDone      ? " (done)"
                 : line == Line::kStopped ? " (stopped)"
                                          : "");
    std::fflush(options_.stream);
    return;
  }
  const double fraction =
      total_ > 0 ? std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_)) : 0.0;
  const int filled = static_cast<int>(fraction * options_.width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar += std::string(static_cast<std::size_t>(options_.width - filled), '.');
  const double elapsed = std::chrono::duration<double>(options_.now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  const double remaining = rate > 0 ? static_cast<double>(total_ - done_) / rate : -1.0;
  std::fprintf(options_.stream,
               "\r%s [%s] %ld/%ld %3.0f%% %.2f it/s %s %s %s\033[K%s",
               label_.c_str(),
               bar.c_str(),
               done_,
               total_,
               100.0 * fraction,
               rate,
               line == Line::kDone      ? "elapsed"
               : line == Line::kStopped ? "stopped after"
                                        : "ETA",
               FormatDuration(final_line ? elapsed : remaining).c_str(),
               postfix_.c_str(),
               final_line ? "\n" : "");
  std::fflush(options_.stream);
}

}  // namespace teflow
