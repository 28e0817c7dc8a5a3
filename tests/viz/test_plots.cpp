// The chart kit behind loss.png: lines and pastes pixel by pixel, tick values, the moving average,
// the CSV reader's errors, a chart whose series lands where its values say, and the loss curve
// from a trainer-shaped log.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../framework/test_helpers.hpp"
#include "teflow/core/error.hpp"
#include "teflow/viz/image.hpp"
#include "teflow/viz/line_plot.hpp"
#include "teflow/viz/loss_curve.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;
using test::ErrorOf;

bool Same(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

TEST(Image, LinesIncludeBothEndsAndPasteCopiesAtAnOffset) {
  Image img(10, 10);
  const Rgb red{255, 0, 0};
  img.DrawLine(1, 1, 7, 4, red);
  EXPECT_TRUE(Same(img.At(1, 1), red));
  EXPECT_TRUE(Same(img.At(7, 4), red));
  EXPECT_TRUE(Same(img.At(3, 2), red));  // (3 - 1) * 3 / 6 = 1 row down, rounded
  EXPECT_TRUE(Same(img.At(1, 4), {255, 255, 255}));
  Image small(2, 2, {0, 0, 255});
  img.Paste(small, 8, 8);
  img.Paste(small, 9, 9);  // partly outside: dropped, no crash
  EXPECT_TRUE(Same(img.At(8, 8), {0, 0, 255}));
  EXPECT_TRUE(Same(img.At(9, 9), {0, 0, 255}));
  EXPECT_TRUE(Same(img.At(7, 8), {255, 255, 255}));
}

TEST(LinePlot, NiceTicksAreOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_EQ(NiceTicks(0, 10), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  const std::vector<double> small = NiceTicks(0.13, 0.61, 4);  // raw step 0.12 -> 0.2
  ASSERT_EQ(small.size(), 3u);
  for (std::size_t i = 0; i < small.size(); ++i)
    EXPECT_NEAR(small[i], 0.2 * static_cast<double>(i + 1), 1e-12);
  const std::vector<double> t = NiceTicks(-3, 47, 5);
  EXPECT_EQ(t.front(), 0);
  EXPECT_EQ(t.back(), 40);
  EXPECT_EQ(t[1], 10);
}

TEST(LinePlot, MovingAverageIsCentredAndSkipsNonFiniteValues) {
  const double nan = std::nan("");
  const std::vector<double> m = MovingAverage({1, 2, nan, 4, 5}, 3);
  EXPECT_DOUBLE_EQ(m[0], 1.5);  // (1 + 2) / 2 at the start
  EXPECT_DOUBLE_EQ(m[1], 1.5);  // (1 + 2) / 2, the NaN left out
  EXPECT_DOUBLE_EQ(m[2], 3.0);  // (2 + 4) / 2
  EXPECT_DOUBLE_EQ(m[4], 4.5);
  EXPECT_TRUE(std::isnan(MovingAverage({nan}, 3)[0]));
  EXPECT_EQ(MovingAverage({1, 2, 3}, 1), (std::vector<double>{1, 2, 3}));
}

TEST(LinePlot, ASeriesIsDrawnWhereItsValuesAreAndNonPositiveValuesBreakALogLine) {
  const Rgb blue{31, 119, 180};
  // y = 1 for x in 0..10, then y = 3 at x = 10: the chart's y range is [1, 3] padded by 4 %.
  const Image img = RenderLinePlot({{"a", {0, 5, 10}, {1, 1, 3}, blue, false}},
                                   PlotOptions().width(500).height(300).title("t"));
  // The plot area spans x 80..480 and y 60..254 (the legend row under the title above it); the flat
  // part sits near the bottom at y = 254 - (1 - 0.92) / 2.16 * 194.
  const int y = 254 - static_cast<int>(std::lround((1 - 0.92) / 2.16 * 194));
  int hits = 0;
  for (int dy = -2; dy <= 2; ++dy) hits += Same(img.At(180, y + dy), blue);
  EXPECT_GE(hits, 1);
  EXPECT_FALSE(Same(img.At(180, 100), blue));
  EXPECT_TRUE(Same(img.At(90, 39), blue));  // the legend's colour bar: x 80..104, y 37..41
  // On a log axis a zero breaks the line: no pixel of the series between x = 0 and x = 5.
  const Image log = RenderLinePlot({{"b", {0, 5, 10}, {1, 0, 1}, blue, false}},
                                   PlotOptions().width(500).height(300).log_y(true));
  bool drawn_between = false;
  for (int yy = 60; yy <= 254; ++yy) drawn_between |= Same(log.At(200, yy), blue);
  EXPECT_FALSE(drawn_between);
}

TEST(LossCurve, CsvErrorsNameTheFileLineAndColumns) {
  const fs::path dir =
      fs::temp_directory_path() / ("teflow_test_plots_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bad.csv") << "epoch,step,loss\n0,1,0.5\n0,2\n";
  EXPECT_NE(ErrorOf<DataError>([&] {
              ReadCsvColumns((dir / "bad.csv").string());
            }).find("bad.csv: line 3 has 2 cells; the header has 3"),
            std::string::npos);
  std::ofstream(dir / "ok.csv") << "epoch,step,loss\n0,1,0.5\n0,2,nan\n";
  const CsvColumns csv = ReadCsvColumns((dir / "ok.csv").string());
  EXPECT_EQ(csv.Column("loss")[0], 0.5);
  EXPECT_TRUE(std::isnan(csv.Column("loss")[1]));
  EXPECT_NE(ErrorOf<DataError>([&] {
              csv.Column("lr");
            }).find("no column 'lr'; columns: epoch, step, loss"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(LossCurve, DrawsTheTermsAndTheValidationBelowThem) {
  const fs::path dir =
      fs::temp_directory_path() / ("teflow_test_curve_" + std::to_string(getpid()));
  fs::create_directories(dir);
  {
    std::ofstream log(dir / "metrics.csv");
    log << "epoch,step,lr,loss,chamfer,dynamic_cluster,seconds\n";
    for (int s = 1; s <= 120; ++s)
      log << s / 60 << "," << s << ",0.002," << 2.0 / s << "," << 1.0 / s << ",0,0.1\n";
  }
  WriteLossCurve((dir / "metrics.csv").string(),
                 (dir / "validation.csv").string(),
                 "m",
                 (dir / "a.png").string(),
                 "x");
  std::ofstream(dir / "validation.csv") << "epoch,step,m\n0,60,0.9\n1,120,0.7\n";
  WriteLossCurve((dir / "metrics.csv").string(),
                 (dir / "validation.csv").string(),
                 "m",
                 (dir / "b.png").string(),
                 "x");
  ASSERT_TRUE(fs::exists(dir / "a.png"));
  ASSERT_TRUE(fs::exists(dir / "b.png"));
  EXPECT_GT(fs::file_size(dir / "b.png"),
            fs::file_size(dir / "a.png"));  // the validation panel added
  EXPECT_THROW(WriteLossCurve((dir / "metrics.csv").string(),
                              (dir / "validation.csv").string(),
                              "other",
                              (dir / "c.png").string(),
                              "x"),
               DataError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teflow
