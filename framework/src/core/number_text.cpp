#include "teflow/core/number_text.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace teflow {

std::string ShortestDouble(double v, const char* nan_text, bool inf_as_nan_text) {
  if (std::isnan(v) || (std::isinf(v) && inf_as_nan_text)) return nan_text;
  if (std::isinf(v)) return v > 0 ? "1e999" : "-1e999";
  char buf[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string FixedDecimal(double v, int digits, const char* non_finite) {
  if (non_finite != nullptr && !std::isfinite(v)) return non_finite;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace teflow

namespace teflow {

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(
              buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace teflow
