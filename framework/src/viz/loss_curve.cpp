#include "teflow/viz/loss_curve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/viz/line_plot.hpp"

namespace teflow {
namespace {

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

}  // namespace

bool CsvColumns::Has(const std::string& name) const {
  return std::find(names.begin(), names.end(), name) != names.end();
}

const std::vector<double>& CsvColumns::Column(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    std::string all;
    for (const std::string& n : names) all += (all.empty() ? "" : ", ") + n;
    throw DataError("csv: no column '" + name + "'; columns: " + all);
  }
  return values[static_cast<std::size_t>(it - names.begin())];
}

CsvColumns ReadCsvColumns(const std::string& path) {
  std::stringstream in(ReadFileText(path));
  CsvColumns csv;
  std::string line;
  if (!std::getline(in, line)) throw DataError(path + ": empty file; expected a CSV header line");
  csv.names = SplitCells(line);
  csv.values.resize(csv.names.size());
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCells(line);
    if (cells.size() != csv.names.size()) {
      throw DataError(path + ": line " + std::to_string(row) + " has " +
                      std::to_string(cells.size()) + " cells; the header has " +
                      std::to_string(csv.names.size()));
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      csv.values[c].push_back(end == cells[c].c_str() ? std::nan("") : v);
    }
  }
  return csv;
}

std::vector<double> MovingAverage(const std::vector<double>& v, int window) {
  const int n = static_cast<int>(v.size());
  const int half = std::max(0, window / 2);
  std::vector<double> out(v.size(), std::nan(""));
  for (int i = 0; i < n; ++i) {
    double sum = 0;
    int count = 0;
    for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j)
      if (std::isfinite(v[static_cast<std::size_t>(j)]))
        sum += v[static_cast<std::size_t>(j)], ++count;
    if (count > 0) out[static_cast<std::size_t>(i)] = sum / count;
  }
  return out;
}

void WriteLossCurve(const std::string& metrics_csv,
                    const std::string& validation_csv,
                    const std::string& monitor,
                    const std::string& png,
                    const std::string& title) {
  const CsvColumns log = ReadCsvColumns(metrics_csv);
  const std::vector<double>& steps = log.Column("step");
  const int window = std::max(1, static_cast<int>(steps.size() / 50));
  std::vector<PlotSeries> series;
  for (const std::string& name : log.names) {
    if (name == "epoch" || name == "step" || name == "lr" || name == "seconds") continue;
    const std::vector<double>& v = log.Column(name);
    // A term that never exceeds 0 has no place on a log axis: the legend says so instead.
    const bool positive =
        std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x > 0; });
    series.push_back({positive ? name : name + " (always 0)",
                      steps,
                      MovingAverage(v, window),
                      SeriesColour(series.size()),
                      false});
  }
  const std::string smoothing =
      window > 1 ? " (moving average of " + std::to_string(window) + " steps)" : "";
  Image losses = RenderLinePlot(series,
                                PlotOptions()
                                    .title(title + ": loss terms per step" + smoothing)
                                    .x_label("step")
                                    .log_y(true)
                                    .height(460));
  const bool validated = std::filesystem::exists(validation_csv);
  Image validation(losses.width(), 0);
  if (validated) {
    const CsvColumns val = ReadCsvColumns(validation_csv);
    validation =
        RenderLinePlot({{monitor, val.Column("step"), val.Column(monitor), SeriesColour(1), true}},
                       PlotOptions()
                           .title("validation: " + monitor + " (lower is better)")
                           .x_label("step")
                           .height(300));
  }
  Image page(losses.width(), losses.height() + validation.height(), {255, 255, 255});
  page.Paste(losses, 0, 0);
  if (validated) page.Paste(validation, 0, losses.height());
  page.WritePng(png);
}

}  // namespace teflow
