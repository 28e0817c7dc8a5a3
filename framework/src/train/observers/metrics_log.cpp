// MetricsLog: metrics.jsonl and metrics.csv, one line per step (teflow/train/observers.hpp).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "teflow/core/files.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/train/observers.hpp"
#include "teflow/train/trainer.hpp"

namespace teflow {

namespace fs = std::filesystem;

void CutLogAfterStep(const std::string& file, int64_t last_step, bool csv) {
  std::ifstream in(file);
  if (!in) return;
  std::string line, kept;
  bool header = csv;
  while (std::getline(in, line)) {
    if (header) {
      kept += line + "\n";
      header = false;
      continue;
    }
    int64_t step = -1;
    if (csv) {
      const std::size_t comma = line.find(',');
      if (comma != std::string::npos) step = std::atoll(line.c_str() + comma + 1);
    } else {
      const std::size_t at = line.find("\"step\": ");
      if (at != std::string::npos) step = std::atoll(line.c_str() + at + 8);
    }
    if (step >= 1 && step <= last_step) kept += line + "\n";
  }
  in.close();
  WriteFileAtomically(file, kept);
}

void MetricsLog::OnStart(TrainContext& context) {
  if (!context.writer) return;  // the other ranks' streams stay closed
  const fs::path dir(context.job.output_dir);
  const bool resumed = context.resumed_from_step >= 0;
  if (resumed) {
    CutLogAfterStep((dir / "metrics.jsonl").string(), context.progress.steps, false);
    CutLogAfterStep((dir / "metrics.csv").string(), context.progress.steps, true);
  }
  const auto mode = resumed ? std::ios::app : std::ios::trunc;
  jsonl_.open(dir / "metrics.jsonl", mode);
  csv_.open(dir / "metrics.csv", mode);
  csv_header_ = context.resumed_from_step > 0;
}

TrainObserver::Decision MetricsLog::OnStep(TrainContext& context, const StepEvent& step) {
  if (!context.writer) return Decision::kContinue;
  jsonl_ << "{\"epoch\": " << step.epoch << ", \"step\": " << step.step
         << ", \"lr\": " << JsonNumber(step.lr) << ", \"loss\": " << JsonNumber(step.loss);
  for (std::size_t k = 0; k < step.term_names.size(); ++k)
    jsonl_ << ", \"" << step.term_names[k] << "\": " << JsonNumber(step.term_values[k]);
  jsonl_ << ", \"seconds\": " << JsonNumber(context.seconds) << "}\n";
  if (!csv_header_) {
    csv_ << "epoch,step,lr,loss";
    for (const std::string& name : step.term_names) csv_ << "," << name;
    csv_ << ",seconds\n";
    csv_header_ = true;
  }
  csv_ << step.epoch << "," << step.step << "," << ShortestDouble(step.lr) << ","
       << ShortestDouble(step.loss);
  for (double v : step.term_values) csv_ << "," << ShortestDouble(v);
  csv_ << "," << ShortestDouble(context.seconds) << "\n";
  // Flushed every step: a checkpoint or a crash never finds the lines before it unwritten.
  jsonl_.flush();
  csv_.flush();
  if (!jsonl_ || !csv_) {
    const std::string dir = context.job.output_dir;
    throw WriteError(dir + "/metrics.jsonl or metrics.csv: writing step " +
                     std::to_string(step.step) + " failed (disk full?)");
  }
  return Decision::kContinue;
}

}  // namespace teflow
