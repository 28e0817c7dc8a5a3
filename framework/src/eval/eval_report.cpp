// Text, CSV and JSON renderings of an EvalReport.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "teflow/core/number_text.hpp"
#include "teflow/core/version.hpp"
#include "teflow/eval/evaluator.hpp"

namespace teflow {

std::string EvalReport::ToText() const {
  std::string out;
  for (const Table& t : tables)
    out += t.text + (t.text.empty() || t.text.back() == '\n' ? "" : "\n");
  out += std::to_string(frames) + " frame(s) evaluated\n";
  for (const std::string& n : notes) out += "note: " + n + "\n";
  return out;
}

std::string EvalReport::ToCsv() const {
  std::string out = "key,value\n";
  for (const MetricValue& v : values) out += v.key + "," + ShortestDouble(v.value, "nan") + "\n";
  return out;
}

std::string EvalReport::ToJson() const {
  std::ostringstream out;
  out << "{\n  \"teflow_version\": " << JsonString(TEFLOW_VERSION_STRING) << ",\n  \"context\": {";
  for (std::size_t i = 0; i < context.size(); ++i) {
    out << (i ? "," : "") << "\n    " << JsonString(context[i].first) << ": "
        << JsonString(context[i].second);
  }
  out << (context.empty() ? "" : "\n  ") << "},\n  \"frames\": " << frames << ",\n  \"metrics\": {";
  for (std::size_t i = 0; i < values.size(); ++i) {
    out << (i ? "," : "") << "\n    " << JsonString(values[i].key) << ": "
        << ShortestDouble(values[i].value, "null");
  }
  out << (values.empty() ? "" : "\n  ") << "},\n  \"notes\": [";
  for (std::size_t i = 0; i < notes.size(); ++i) out << (i ? ", " : "") << JsonString(notes[i]);
  out << "]\n}\n";
  return out.str();
}

}  // namespace teflow
