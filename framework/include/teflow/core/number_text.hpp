// teflow/core/number_text.hpp — doubles and strings as text for result files (CSV, JSON, reports).
#pragma once

#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

/// The shortest decimal text (%g, 6 to 17 digits) that reads back as exactly `v`; `non_finite`
/// for NaN, and "1e999" / "-1e999" for ±inf unless `non_finite` is used for them too.
TEFLOW_API std::string ShortestDouble(double v,
                                      const char* nan_text = "nan",
                                      bool inf_as_nan_text = false);

/// `v` with `digits` decimals (%.*f); NaN and ±inf as `non_finite` when given, else as printf
/// writes them.
TEFLOW_API std::string FixedDecimal(double v, int digits = 3, const char* non_finite = nullptr);

/// A JSON number: ShortestDouble, and null for NaN and ±inf (JSON has neither).
inline std::string JsonNumber(double v) {
  return ShortestDouble(v, "null", /*inf_as_nan_text=*/true);
}

/// A JSON string literal: `s` quoted, with ", \\ and control characters escaped.
TEFLOW_API std::string JsonString(const std::string& s);

}  // namespace teflow
