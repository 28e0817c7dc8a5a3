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

struct Report {
  std::string file, experiment, profile;
  std::vector<ReportVariant> variants;
};

Report ReadReport(const std::string& file, const std::string& key) {
  if (!std::filesystem::exists(file))
    throw ConfigError(file +
                      ": no such report (a run's report.json, e.g. runs/ablate_pool/report.json)");
  const ConfigNode root = ParseYaml(ReadFileText(file), file);
  const ConfigNode* name = root.Find("experiment");
  const ConfigNode* variants = root.Find("variants");
  if (name == nullptr || !name->IsScalar() || variants == nullptr || !variants->IsSequence())
    throw ConfigError(file +
                      ": not a teflow-run report.json (needs 'experiment' and a 'variants' list)");
  Report out;
  out.file = file;
  out.experiment = name->text();
  const ConfigNode* profile = root.Find("profile");
  if (profile != nullptr && profile->IsScalar()) out.profile = profile->text();
  for (const ConfigNode& v : variants->items()) {
    ReportVariant r;
    const ConfigNode* n = v.Find("name");
    r.name = n != nullptr ? n->text() : "";
    const ConfigNode* ok = v.Find("ok");
    if (ok == nullptr || !ok->IsScalar() || ok->AsBool()) r.ours = NumberOrNaN(v.Find("ours"), key);
    r.paper = NumberOrNaN(v.Find("paper"), key);
    out.variants.push_back(r);
  }
  return out;
}

// One run's report files: the argument itself when it names a file, else its '+'-separated parts
// (a run made with several `teflow-run --only` calls).
std::vector<std::string> RunParts(const std::string& run) {
  if (std::filesystem::exists(run) || run.find('+') == std::string::npos) return {run};
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (std::size_t plus = run.find('+');; plus = run.find('+', begin)) {
    parts.push_back(run.substr(begin, plus - begin));
    if (plus == std::string::npos) break;
    begin = plus + 1;
  }
  for (const std::string& part : parts)
    if (part.empty())
      throw ConfigError("'" + run +
                        "': an empty part (a run of several reports is written a.json+b.json)");
  return parts;
}

// One run read from its parts: their variants together, in the order given. A variant in two
// parts, or parts of different profiles, is refused: the run would not be one run.
Report ReadRun(const std::vector<std::string>& parts, const std::string& key) {
  Report merged;
  for (const std::string& file : parts) {
    Report part = ReadReport(file, key);
    if (merged.file.empty()) {
      merged = part;
      continue;
    }
    if (part.experiment != merged.experiment)
      throw ConfigError(file + ": a report of experiment '" + part.experiment + "', not '" +
                        merged.experiment + "' like " + merged.file + " in the same run");
    if (part.profile != merged.profile)
      throw ConfigError(file + ": profile '" + part.profile + "', not '" + merged.profile +
                        "' like " + merged.file + " in the same run");
    for (const ReportVariant& v : part.variants) {
      for (const ReportVariant& seen : merged.variants)
        if (seen.name == v.name)
          throw ConfigError(file + ": variant '" + v.name + "' is also in " + merged.file +
                            " of the same run; give each variant once per run");
      merged.variants.push_back(v);
    }
  }
  return merged;
}

// Every variant of the runs, in order of first appearance; with `only`, those, in that order.
std::vector<std::string> VariantNames(const std::vector<Report>& runs,
                                      const std::vector<std::string>& only) {
  std::vector<std::string> all;
  for (const Report& run : runs)
    for (const ReportVariant& v : run.variants)
      if (std::find(all.begin(), all.end(), v.name) == all.end()) all.push_back(v.name);
  if (only.empty()) return all;
  for (const std::string& name : only)
    if (std::find(all.begin(), all.end(), name) == all.end()) {
      std::string known;
      for (const std::string& a : all) known += (known.empty() ? "" : ", ") + a;
      throw ConfigError("--only " + name + ": no such variant in the reports (they have: " + known +
                        ")");
    }
  return only;
}

// The first path component in which the files differ (runs/seed-1/ablate_pool/report.json and
// runs/seed-2/... give seed-1, seed-2); "run k" when they do not differ.
std::vector<std::string> RunHeadings(const std::vector<std::vector<std::string>>& runs) {
  std::vector<std::string> files;
  for (const auto& parts : runs) files.push_back(parts.front());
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

SeedSummary SummarizeReports(const std::vector<std::string>& runs,
                             const std::string& key,
                             double noise_sd,
                             const std::vector<std::string>& only) {
  if (runs.empty()) throw ConfigError("no report.json given: name one or more runs' report files");
  if (key.empty())
    throw ConfigError("--key is empty: give a metric key such as bucketed_epe.dynamic.mean");
  if (!(noise_sd >= 0) || !std::isfinite(noise_sd))
    throw ConfigError(
        "--noise-sd " + std::to_string(noise_sd) +
        ": expected a standard deviation >= 0 (e.g. the seed spread measured for the profile)");
  SeedSummary s;
  s.key = key;
  s.noise_sd = noise_sd;
  std::vector<std::vector<std::string>> parts;
  for (const std::string& run : runs) parts.push_back(RunParts(run));
  s.runs = RunHeadings(parts);
  std::vector<Report> reports;
  for (const auto& run : parts) {
    reports.push_back(ReadRun(run, key));
    const Report& first = reports.front();
    const Report& r = reports.back();
    if (r.experiment != first.experiment)
      throw ConfigError(r.file + ": a report of experiment '" + r.experiment + "', not '" +
                        first.experiment + "' like " + first.file);
    if (r.profile != first.profile)
      throw ConfigError(r.file + ": a run on profile '" + r.profile + "', not '" + first.profile +
                        "' like " + first.file + " (runs of different profiles do not compare)");
  }
  s.experiment = reports.front().experiment;
  for (const std::string& name : VariantNames(reports, only)) {
    SeedVariant v;
    v.name = name;
    v.paper = kNaN;
    double sum = 0;
    for (const auto& report : reports) {
      double value = kNaN;
      for (const ReportVariant& r : report.variants)
        if (r.name == name) {
          value = r.ours;
          if (!std::isfinite(v.paper)) v.paper = r.paper;
        }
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
  const int run_count = static_cast<int>(runs.size());
  for (const SeedVariant& a : s.variants)
    for (const SeedVariant& b : s.variants) {
      if (&a == &b || !std::isfinite(a.paper) || !std::isfinite(b.paper) || !(a.paper < b.paper))
        continue;
      SeedOrdering o;
      o.better = a.name;
      o.worse = b.name;
      o.judged = a.runs == run_count && b.runs == run_count;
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
