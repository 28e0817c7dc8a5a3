#include "teflow/run/seed_summary.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "teflow/core/config.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/number_text.hpp"

namespace teflow {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct ReportVariant {
  std::string name;
  double ours = kNaN, paper = kNaN;
};

double NumberOrNaN(const ConfigNode* map, const std::string& key) {
  if (map == nullptr || !map->IsMap()) return kNaN;
  const ConfigNode* v = map->Find(key);
  return v != nullptr && v->IsScalar() ? v->AsDouble() : kNaN;
}

std::vector<ReportVariant> ReadReport(const std::string& file,
                                      const std::string& key,
                                      std::string& experiment) {
  if (!std::filesystem::exists(file))
    throw ConfigError(file +
                      ": no such report (a run's report.json, e.g. runs/ablate_pool/report.json)");
  const ConfigNode root = ParseYaml(ReadFileText(file), file);
  const ConfigNode* name = root.Find("experiment");
  const ConfigNode* variants = root.Find("variants");
  if (name == nullptr || !name->IsScalar() || variants == nullptr || !variants->IsSequence())
    throw ConfigError(file +
                      ": not a teflow-run report.json (needs 'experiment' and a 'variants' list)");
  experiment = name->text();
  std::vector<ReportVariant> out;
  for (const ConfigNode& v : variants->items()) {
    ReportVariant r;
    const ConfigNode* n = v.Find("name");
    r.name = n != nullptr ? n->text() : "";
    const ConfigNode* ok = v.Find("ok");
    if (ok == nullptr || !ok->IsScalar() || ok->AsBool()) r.ours = NumberOrNaN(v.Find("ours"), key);
    r.paper = NumberOrNaN(v.Find("paper"), key);
    out.push_back(r);
  }
  return out;
}

// The first path component in which the files differ (runs/seed-1/ablate_pool/report.json and
// runs/seed-2/... give seed-1, seed-2); "run k" when they do not differ.
std::vector<std::string> RunHeadings(const std::vector<std::string>& files) {
  std::vector<std::vector<std::string>> parts;
  for (const std::string& f : files) {
    std::vector<std::string> p;
    for (const auto& c : std::filesystem::path(f).lexically_normal()) p.push_back(c.string());
    parts.push_back(p);
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < files.size(); ++i) out.push_back("run " + std::to_string(i + 1));
  if (files.size() < 2) {
    const std::filesystem::path parent =
        std::filesystem::path(files.front()).lexically_normal().parent_path();
    if (!parent.empty()) out.front() = parent.filename().string();
    return out;
  }
  for (std::size_t k = 0;; ++k) {
    bool all_have = true, differ = false;
    for (const auto& p : parts) all_have = all_have && k < p.size();
    if (!all_have) return out;
    for (const auto& p : parts) differ = differ || p[k] != parts.front()[k];
    if (differ) {
      for (std::size_t i = 0; i < parts.size(); ++i) out[i] = parts[i][k];
      return out;
    }
  }
}

std::string Fixed(double v) { return FixedDecimal(v, 3, "—"); }

}  // namespace

SeedSummary SummarizeReports(const std::vector<std::string>& files,
                             const std::string& key,
                             double noise_sd) {
  if (files.empty()) throw ConfigError("no report.json given: name one or more runs' report files");
  if (key.empty())
    throw ConfigError("--key is empty: give a metric key such as bucketed_epe.dynamic.mean");
  if (!(noise_sd >= 0) || !std::isfinite(noise_sd))
    throw ConfigError(
        "--noise-sd " + std::to_string(noise_sd) +
        ": expected a standard deviation >= 0 (e.g. the seed spread measured for the profile)");
  SeedSummary s;
  s.key = key;
  s.noise_sd = noise_sd;
  s.runs = RunHeadings(files);
  std::vector<std::vector<ReportVariant>> reports;
  for (const std::string& f : files) {
    std::string experiment;
    reports.push_back(ReadReport(f, key, experiment));
    if (s.experiment.empty()) s.experiment = experiment;
    if (experiment != s.experiment)
      throw ConfigError(f + ": a report of experiment '" + experiment + "', not '" + s.experiment +
                        "' like " + files.front());
  }
  for (const ReportVariant& first : reports.front()) {
    SeedVariant v;
    v.name = first.name;
    v.paper = first.paper;
    double sum = 0;
    for (const auto& report : reports) {
      double value = kNaN;
      for (const ReportVariant& r : report)
        if (r.name == first.name) value = r.ours;
      v.values.push_back(value);
      if (std::isfinite(value)) {
        sum += value;
        ++v.runs;
      }
    }
    v.mean = v.runs > 0 ? sum / v.runs : kNaN;
    double sq = 0;
    for (double value : v.values)
      if (std::isfinite(value)) sq += (value - v.mean) * (value - v.mean);
    v.sd = v.runs > 1 ? std::sqrt(sq / (v.runs - 1)) : (v.runs == 1 ? 0.0 : kNaN);
    s.variants.push_back(v);
  }
  const int runs = static_cast<int>(files.size());
  for (const SeedVariant& a : s.variants)
    for (const SeedVariant& b : s.variants) {
      if (&a == &b || !std::isfinite(a.paper) || !std::isfinite(b.paper) || !(a.paper < b.paper))
        continue;
      SeedOrdering o;
      o.better = a.name;
      o.worse = b.name;
      o.judged = a.runs == runs && b.runs == runs;
      if (o.judged) {
        o.gap = b.mean - a.mean;
        const auto judged_sd = [&](const SeedVariant& v) { return v.runs > 1 ? v.sd : noise_sd; };
        o.larger_sd = std::max(judged_sd(a), judged_sd(b));
        o.held = a.mean < b.mean && o.gap > o.larger_sd;
        ++s.judged;
        s.held += o.held ? 1 : 0;
      }
      s.orderings.push_back(o);
    }
  return s;
}

std::string SeedSummaryMarkdown(const SeedSummary& s) {
  std::ostringstream out;
  out << "Experiment " << s.experiment << ", " << s.key << ", " << s.runs.size()
      << " run(s)\n\n| variant |";
  for (const std::string& r : s.runs) out << " " << r << " |";
  out << " mean ± sd | paper |\n| --- |";
  for (std::size_t i = 0; i < s.runs.size(); ++i) out << " --- |";
  out << " --- | --- |\n";
  for (const SeedVariant& v : s.variants) {
    out << "| " << v.name << " |";
    for (double value : v.values) out << " " << Fixed(value) << " |";
    out << " " << Fixed(v.mean) << " ± " << Fixed(v.sd)
        << (v.runs < static_cast<int>(s.runs.size()) ? " (" + std::to_string(v.runs) + " runs)"
                                                     : "")
        << " | " << Fixed(v.paper) << " |\n";
  }
  out << "\nPaper orderings (lower is better; held = the means are ordered as the paper's and the "
         "gap exceeds the larger sd):\n\n";
  if (s.orderings.empty())
    out << "- none: fewer than two variants have a paper value on " << s.key << "\n";
  for (const SeedOrdering& o : s.orderings) {
    out << "- " << o.better << " < " << o.worse << ": ";
    if (!o.judged) {
      out << "no value (a run lacks one of them)\n";
      continue;
    }
    out << (o.held ? "held" : "not held") << " (gap " << Fixed(o.gap) << ", larger sd "
        << Fixed(o.larger_sd) << ")\n";
  }
  const bool single = std::any_of(
      s.variants.begin(), s.variants.end(), [](const SeedVariant& v) { return v.runs == 1; });
  if (s.noise_sd > 0 && single)
    out << "\nA variant with one run is judged against the given noise sd, " << Fixed(s.noise_sd)
        << ".\n";
  out << "\nHeld: " << s.held << " of " << s.judged << " judged orderings\n";
  return out.str();
}

}  // namespace teflow
