// Progress bar: rate and ETA from an injected clock; plain periodic lines off a terminal.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "teflow/core/progress.hpp"

namespace teflow {
namespace {

TEST(Progress, FormatDuration) {
  EXPECT_EQ(FormatDuration(0), "00:00");
  EXPECT_EQ(FormatDuration(75.4), "01:15");
  EXPECT_EQ(FormatDuration(3725), "1:02:05");
  EXPECT_EQ(FormatDuration(-1), "--:--");
}

TEST(Progress, PlainModePrintsRateEtaAtIntervalsAndAtTheEnd) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* stream = open_memstream(&buffer, &size);
  double now_s = 0.0;
  ProgressBar::Options options;
  options.stream = stream;
  options.interactive = 0;
  options.plain_interval_s = 10.0;
  options.now = [&] {
    return ProgressBar::Clock::time_point(std::chrono::duration_cast<ProgressBar::Clock::duration>(
        std::chrono::duration<double>(now_s)));
  };
  {
    ProgressBar bar("train v1", 100, options);
    EXPECT_FALSE(bar.interactive());
    now_s = 5.0;
    bar.Advance(10);  // 5 s < interval: no line
    now_s = 20.0;
    bar.Advance(30, "loss=0.5");  // 40 done in 20 s: 2 it/s, 60 left: ETA 30 s
    EXPECT_EQ(bar.PlainLine(),
              "train v1: 40/100 (40%) 2.00 it/s, elapsed 00:20, ETA 00:30, loss=0.5");
    now_s = 50.0;
    bar.Advance(60);
    bar.Finish();
  }
  {
    ProgressBar left(
        "labels scene-1", 10, options);  // an exception leaves the work: the bar says so
    left.Advance(3);
  }
  std::fclose(stream);
  const std::string out(buffer, size);
  std::free(buffer);
  EXPECT_EQ(out,
            "train v1: 40/100 (40%) 2.00 it/s, elapsed 00:20, ETA 00:30, loss=0.5\n"
            "train v1: 100/100 (100%) 2.00 it/s, elapsed 00:50, ETA 00:00, loss=0.5\n"
            "train v1: 100/100 (100%) 2.00 it/s, elapsed 00:50, ETA 00:00, loss=0.5 (done)\n"
            "labels scene-1: 3/10 (30%) 0.00 it/s, elapsed 00:00, ETA --:-- (stopped)\n");
  EXPECT_EQ(out.find('\r'), std::string::npos);
}

TEST(Progress, ANullStreamDrawsNothing) {
  ProgressBar::Options options;
  options.stream = nullptr;  // what the ranks of a job other than rank 0 use
  ProgressBar bar("train v1", 4, options);
  EXPECT_FALSE(bar.interactive());
  bar.Advance(4);
  bar.Finish();
  EXPECT_EQ(bar.done(), 4);
}

}  // namespace
}  // namespace teflow
