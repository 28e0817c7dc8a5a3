#include "teflow/train/step_profile.hpp"

#include <sstream>

#include "teflow/core/number_text.hpp"

namespace teflow {

void StepProfile::Add(const std::string& name, double seconds) {
  for (Part& p : parts_) {
    if (p.name == name) {
      p.seconds += seconds;
      return;
    }
  }
  parts_.push_back({name, seconds});
}

double StepProfile::TotalSeconds() const {
  double total = 0;
  for (const Part& p : parts_) total += p.seconds;
  return total;
}

double StepProfile::Share(const std::string& name) const {
  const double total = TotalSeconds();
  for (const Part& p : parts_)
    if (p.name == name) return total > 0 ? p.seconds / total : 0.0;
  return 0.0;
}

std::string StepProfile::Json() const {
  std::ostringstream out;
  const double per_step = steps_ > 0 ? 1000.0 / static_cast<double>(steps_) : 0.0;
  out << "{\"steps\": " << steps_ << ", \"seconds\": " << JsonNumber(TotalSeconds())
      << ", \"parts\": [";
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    const Part& p = parts_[i];
    out << (i ? ", " : "") << "{\"name\": " << JsonString(p.name)
        << ", \"seconds\": " << JsonNumber(p.seconds)
        << ", \"ms_per_step\": " << JsonNumber(p.seconds * per_step)
        << ", \"share\": " << JsonNumber(Share(p.name)) << "}";
  }
  out << "]}\n";
  return out.str();
}

std::string StepProfile::Summary() const {
  std::ostringstream out;
  const double total = TotalSeconds();
  out << steps_ << " steps, "
      << FixedDecimal(steps_ > 0 ? total / static_cast<double>(steps_) : 0.0, 3) << " s/step";
  for (std::size_t i = 0; i < parts_.size(); ++i)
    out << (i ? ", " : ": ") << parts_[i].name << " "
        << FixedDecimal(100.0 * Share(parts_[i].name), 1) << " %";
  return out.str();
}

}  // namespace teflow
