// teflow/core/progress.hpp — a progress bar with rate and ETA for long work.
//
// On a terminal it redraws one line:
//   train internal_only  [#########.........]  45/100  45%  3.2 it/s  ETA 00:17  loss=0.412
// When the stream is not a terminal (CI, SLURM logs, pipes) it prints a plain line at most every
// `plain_interval_s` seconds and at the end, never carriage returns:
//   train internal_only: 45/100 (45%) 3.2 it/s, ETA 00:17, loss=0.412
// The last line ends "(done)" after Finish(), "(stopped)" when the bar is destroyed unfinished (an
// exception left the work).
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API ProgressBar {
 public:
  using Clock = std::chrono::steady_clock;

  struct Options {
    std::FILE* stream = stderr;  ///< nullptr: draw nothing (the ranks of a job other than rank 0)
    /// -1: detect with isatty(); 0: plain lines; 1: redrawn bar.
    int interactive = -1;
    double plain_interval_s = 10.0;
    int width = 24;  ///< characters of the bar itself
    /// Time source (tests inject a fake clock).
    std::function<Clock::time_point()> now = [] { return Clock::now(); };
  };

  ProgressBar(std::string label, long total);
  ProgressBar(std::string label, long total, Options options);
  ~ProgressBar();  ///< ends the line "stopped" if Finish() was not called
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Advance by `steps`; `postfix` (e.g. "loss=0.41") is shown after the ETA.
  void Advance(long steps = 1, const std::string& postfix = "");
  /// Print the final state (with total elapsed time) once.
  void Finish();

  long done() const { return done_; }
  bool interactive() const { return interactive_; }
  /// The text of the current state, as the plain mode prints it (without newline).
  std::string PlainLine() const;

 private:
  enum class Line { kProgress, kDone, kStopped };
  void Draw(Line line);

  std::string label_;
  long total_;
  long done_ = 0;
  Options options_;
  bool interactive_;
  bool finished_ = false;
  std::string postfix_;
  Clock::time_point start_;
  Clock::time_point last_plain_;
};

/// "mm:ss" below an hour, "h:mm:ss" above; "--:--" for negative or non-finite input.
TEFLOW_API std::string FormatDuration(double seconds);

}  // namespace teflow
