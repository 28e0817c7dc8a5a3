#include "teflow/cluster/agreement.hpp"

#include <torch/torch.h>

#include <map>
#include <utility>

#include "teflow/core/error.hpp"

namespace teflow {

double AdjustedRandIndex(const torch::Tensor& a, const torch::Tensor& b) {
  if (!a.defined() || !b.defined() || a.dim() != 1 || b.dim() != 1 || a.size(0) != b.size(0)) {
    throw ShapeError("AdjustedRandIndex: two [N] labelings of equal length are needed");
  }
  const torch::Tensor x = a.to(torch::kInt64).contiguous(), y = b.to(torch::kInt64).contiguous();
  const int64_t n = x.size(0);
  const int64_t* px = x.data_ptr<int64_t>();
  const int64_t* py = y.data_ptr<int64_t>();
  std::map<std::pair<int64_t, int64_t>, double> cells;
  std::map<int64_t, double> rows, cols;
  for (int64_t i = 0; i < n; ++i) {
    cells[{px[i], py[i]}] += 1;
    rows[px[i]] += 1;
    cols[py[i]] += 1;
  }
  auto pairs = [](double c) { return c * (c - 1) / 2; };
  double index = 0, sum_rows = 0, sum_cols = 0;
  for (const auto& [key, c] : cells) index += pairs(c);
  for (const auto& [key, c] : rows) sum_rows += pairs(c);
  for (const auto& [key, c] : cols) sum_cols += pairs(c);
  const double total = pairs(static_cast<double>(n));
  // sklearn: identical trivial partitions (one group each, or all singletons) score 1.
  if (total == 0 || (rows.size() == cols.size() &&
                     (rows.size() == 1 || rows.size() == static_cast<std::size_t>(n)))) {
    if (rows.size() == cols.size() && cells.size() == rows.size()) return 1.0;
  }
  const double expected = sum_rows * sum_cols / total;
  const double maximum = (sum_rows + sum_cols) / 2;
  if (maximum == expected) return 1.0;
  return (index - expected) / (maximum - expected);
}

}  // namespace teflow
