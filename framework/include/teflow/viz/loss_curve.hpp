// teflow/viz/loss_curve.hpp — the training curves of one run as a PNG: the total loss and every
// named term per step (moving average over ~1/50 of the run, log10 axis, since terms differ by
// orders of magnitude and spike), and, when validation ran, the monitored metric per validation.
//
// Inputs are the trainer's own logs: metrics.csv ("epoch,step,lr,loss,<terms...>,seconds") and
// validation.csv ("epoch,step,<metric keys...>").
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// A CSV with a header line and numeric cells ("nan" allowed), by column.
struct TEFLOW_API CsvColumns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;  ///< values[column][row]
  /// The column called `name`; throws DataError naming the file's columns when absent.
  const std::vector<double>& Column(const std::string& name) const;
  bool Has(const std::string& name) const;
};

/// Throws DataError naming `path` when it cannot be read or a row has the wrong number of cells.
TEFLOW_API CsvColumns ReadCsvColumns(const std::string& path);

/// Centred moving average over `window` points (shorter at the ends); non-finite values are left
/// out of every average (a window with none stays NaN).
TEFLOW_API std::vector<double> MovingAverage(const std::vector<double>& v, int window);

/// Write `png` from `metrics_csv` and, when it exists, `validation_csv` (its `monitor` column).
TEFLOW_API void WriteLossCurve(const std::string& metrics_csv,
                               const std::string& validation_csv,
                               const std::string& monitor,
                               const std::string& png,
                               const std::string& title);

}  // namespace teflow
