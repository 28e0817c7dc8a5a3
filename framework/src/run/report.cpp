#include "teflow/run/report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "teflow/core/config_loader.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/eval/target_quality.hpp"

namespace teflow {
namespace {

std::string Fixed(double v, int digits = 3) { return FixedDecimal(v, digits, "–"); }

double Paper(const VariantResult& r, const std::string& key) {
  const ConfigNode* n = r.paper.Find(key);
  return n && n->IsScalar() ? n->AsDouble() : std::numeric_limits<double>::quiet_NaN();
}

double Ours(const VariantResult& r, const std::string& key) {
  const auto it = r.values.find(key);
  return it == r.values.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

double Target(const VariantResult& r, const std::string& key) {
  const auto it = r.targets.find(key);
  return it == r.targets.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

std::string Percent(double v) { return std::isfinite(v) ? Fixed(100.0 * v, 1) + " %" : "–"; }

std::string Change(double v, double ref) {
  if (!std::isfinite(v) || !std::isfinite(ref) || ref == 0) return "–";
  std::ostringstream s;
  s << std::showpos << std::fixed << std::setprecision(1) << 100.0 * (v - ref) / ref << " %";
  return s.str();
}

// " on 2 ranks (global batch 8)" when a row was trained data-parallel ("2–4 ranks" when rows
// differ),
// "" when every row was trained by one process.
std::string TrainedOnRanks(const std::vector<VariantResult>& results, int64_t batch) {
  int low = 0, high = 0;
  for (const VariantResult& r : results) {
    if (r.steps == 0) continue;  // not trained (a solver, a failed row)
    low = low == 0 ? r.ranks : std::min(low, r.ranks);
    high = std::max(high, r.ranks);
  }
  if (high <= 1) return "";
  if (low == high)
    return " on " + std::to_string(high) + " ranks (global batch " + std::to_string(high * batch) +
           ")";
  return " on " + std::to_string(low) + "–" + std::to_string(high) +
         " ranks (rows differ: see report.json)";
}

// Where a variant's data came from: the train split's source and the split it was scored on, with
// the scene counts a synthetic source generates (e.g. "train: `synth:cpu`, 16 scenes; scored on
// the val split: `synth:cpu`, 6 scenes; 40 frames each").
std::string DataLine(const ExperimentConfig& c) {
  const DataSection& d = c.data();
  const std::string split = c.eval().split();
  const std::string train = d.train().empty() ? d.source() : d.train();
  const std::string own = split == "val" ? d.val() : split == "train" ? d.train() : d.select();
  const std::string scored = own.empty() ? d.source() : own;
  const auto count = [&](const std::string& source, int64_t scenes) {
    return source.rfind("synth:", 0) == 0
               ? ", " + std::to_string(scenes) + (scenes == 1 ? " scene" : " scenes")
               : "";
  };
  const int64_t scored_scenes = split == "val"     ? d.val_scenes()
                                : split == "train" ? d.train_scenes()
                                                   : d.select_scenes();
  const bool synthetic = train.rfind("synth:", 0) == 0 || scored.rfind("synth:", 0) == 0;
  return "train: `" + train + "`" + count(train, d.train_scenes()) + "; scored on the " + split +
         " split: `" + scored + "`" + count(scored, scored_scenes) +
         (synthetic ? "; " + std::to_string(d.frames_per_scene()) + " frames per synthetic scene"
                    : "");
}

// One line per variant on where it stands against the paper by `key` (lower is better, as for
// the EPE metrics): its rank here and in the paper; then the paper's orderings this run holds.
std::string StandingLines(const std::vector<VariantResult>& results,
                          const std::string& key,
                          const std::string& label) {
  std::vector<const VariantResult*> rows;
  for (const VariantResult& r : results)
    if (std::isfinite(Ours(r, key)) && std::isfinite(Paper(r, key))) rows.push_back(&r);
  if (rows.size() < 2) return "";
  const auto rank = [&](const VariantResult* r, bool paper) {
    int k = 1;
    for (const VariantResult* o : rows) {
      const double a = paper ? Paper(*o, key) : Ours(*o, key);
      const double b = paper ? Paper(*r, key) : Ours(*r, key);
      k += a < b ? 1 : 0;
    }
    return k;
  };
  std::ostringstream out;
  const std::string n = std::to_string(rows.size());
  out << "\nWhere each row stands (" << label << ", lower is better; rank among the " << n
      << " rows with a paper number):\n";
  for (const VariantResult* r : rows) {
    const int ours = rank(r, false), paper = rank(r, true);
    out << "* " << r->name << ": " << ours << " of " << n << " here (" << Fixed(Ours(*r, key))
        << "), " << paper << " of " << n << " in the paper (" << Fixed(Paper(*r, key)) << ")"
        << (ours == paper ? ": rank held" : ": rank not held") << "\n";
  }
  int orderings = 0, held = 0;
  for (const VariantResult* a : rows) {
    for (const VariantResult* b : rows) {
      if (!(Paper(*a, key) < Paper(*b, key))) continue;
      ++orderings;
      held += Ours(*a, key) < Ours(*b, key) ? 1 : 0;
    }
  }
  out << "\nThe paper's orderings of these rows held by this run: " << held << " of " << orderings
      << ". One run says nothing of the seed noise; `teflow seeds` over several runs judges "
         "each ordering against it (docs/experiments.md).\n";
  return out.str();
}

}  // namespace

std::map<std::string, double> ReadMetricsJson(const std::string& json_text,
                                              const std::string& origin) {
  std::map<std::string, double> out;
  const ConfigNode root = ParseYaml(json_text, origin);
  if (const ConfigNode* metrics = root.Find("metrics")) {
    for (const auto& key : metrics->Keys()) {
      const ConfigNode& v = metrics->At(key);
      out[key] = v.IsScalar() ? v.AsDouble() : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return out;
}

namespace {

// What the three renderings share: the plan, the rows, the columns, the reference row, the first
// column's key and the target-quality keys.
struct ReportModel {
  const ExperimentPlan& plan;
  const std::vector<VariantResult>& results;
  const ExperimentMeta& meta;
  const ExperimentConfig& config;  ///< the first variant's
  const std::vector<ReportColumn>& columns;
  const VariantResult* reference = nullptr;
  std::string first;                     ///< the first column's key ("" without columns)
  std::vector<std::string> target_keys;  ///< TargetQuality::Values()'s keys, in order
  bool any_oracle = false;

  ReportModel(const ExperimentPlan& p, const std::vector<VariantResult>& r)
      : plan(p),
        results(r),
        meta(p.meta()),
        config(p.variants.front().config),
        columns(p.meta().columns()) {
    for (const VariantResult& row : results) {
      if (row.name == meta.reference_variant()) reference = &row;
      any_oracle = any_oracle || !row.oracle.empty();
    }
    first = columns.empty() ? "" : columns.front().key();
    for (const auto& [key, value] : TargetQuality().Values()) target_keys.push_back(key);
  }
  static std::string Label(const ReportColumn& col) {
    return col.label().empty() ? col.key() : col.label();
  }
};

// The title, the experiment, profile and data line.
void MarkdownHeader(const ReportModel& m, std::ostringstream& md) {
  const ExperimentMeta& meta = m.meta;
  const ExperimentConfig& c = m.config;
  const std::vector<VariantResult>& results = m.results;
  const ExperimentPlan& plan = m.plan;
  md << "# " << (meta.title().empty() ? meta.name() : meta.title()) << "\n\n";
  md << "Experiment `" << meta.name() << "`"
     << (meta.paper_table().empty() ? "" : ", paper table `" + meta.paper_table() + "`")
     << ". Profile `" << plan.profile << "`; data: " << DataLine(c) << "; " << c.train().epochs()
     << " epoch(s), batch " << c.train().batch_size()
     << TrainedOnRanks(results, c.train().batch_size())
     << (c.train().max_steps() > 0 ? ", at most " + std::to_string(c.train().max_steps()) + " steps"
                                   : std::string())
     << ". Ours is measured by this run; the paper's numbers are Argoverse 2 at paper scale, so "
        "compare the ordering of "
        "the rows, not the values, unless the profile is `paper` on real data.\n\n";
}

// The table: ours beside the paper's per column, the change against the reference, the targets.
void MarkdownTable(const ReportModel& m, std::ostringstream& md) {
  const std::vector<ReportColumn>& columns = m.columns;
  const VariantResult* reference = m.reference;
  const std::string& first = m.first;
  const auto label = ReportModel::Label;
  md << "| variant |";
  for (const ReportColumn& col : columns)
    md << " " << label(col) << " (ours) | " << label(col) << " (paper) |";
  if (reference)
    md << " " << (columns.empty() ? "" : label(columns.front())) << " vs " << reference->name
       << " (ours / paper) |";
  md << " target EPE (median) | labels DA | steps | train s |\n|---|";
  for (std::size_t i = 0; i < columns.size(); ++i) md << "---|---|";
  if (reference) md << "---|";
  md << "---|---|---|---|\n";
  for (const VariantResult& r : m.results) {
    md << "| " << r.name << (r.oracle.empty() ? "" : " †")
       << (r.status == "ok" ? "" : " (" + r.status + ")") << " |";
    for (const ReportColumn& col : columns)
      md << " " << Fixed(Ours(r, col.key())) << " | " << Fixed(Paper(r, col.key())) << " |";
    if (reference) {
      md << " " << Change(Ours(r, first), Ours(*reference, first)) << " / "
         << Change(Paper(r, first), Paper(*reference, first)) << " |";
    }
    md << " " << Fixed(Target(r, "targets.epe_median")) << " | "
       << Percent(Target(r, "labels.dynamic_accuracy")) << " | " << r.steps << " | "
       << Fixed(r.train_seconds, 1) << " |\n";
  }
}

// The lines under the table: other data, where each row stands, the weights, withheld paper
// numbers, the oracle rows.
void MarkdownNotes(const ReportModel& m, std::ostringstream& md) {
  const ExperimentConfig& c = m.config;
  const std::vector<VariantResult>& results = m.results;
  const std::vector<ReportColumn>& columns = m.columns;
  const std::string& first = m.first;
  const auto label = ReportModel::Label;
  for (const VariantPlan& v : m.plan.variants) {  // rows whose data differ from the first row's
    if (DataLine(v.config) != DataLine(c))
      md << "\nData of " << v.name << ": " << DataLine(v.config) << ".\n";
  }
  if (!columns.empty()) md << StandingLines(results, first, label(columns.front()));
  bool any_weights = false;
  for (const VariantResult& r : results) any_weights = any_weights || !r.weights.empty();
  if (any_weights) {
    md << "\nWeights scored:";
    for (const VariantResult& r : results)
      if (!r.weights.empty()) md << "\n* " << r.name << ": " << r.weights;
    md << "\n";
  }
  for (const VariantResult& r : results) {
    if (!r.paper_withheld.empty())
      md << "\nPaper numbers not shown for " << r.name << ": " << r.paper_withheld << ".\n";
  }
  if (m.any_oracle) {
    md << "\n† reads the ground truth (an oracle rung: a ceiling, not a self-supervised result):";
    for (const VariantResult& r : results) {
      if (r.oracle.empty()) continue;
      md << " " << r.name << " (";
      for (std::size_t i = 0; i < r.oracle.size(); ++i) md << (i ? ", " : "") << r.oracle[i];
      md << ")";
    }
    md << ".\n";
  }
}

// The second table: every row's supervision targets and labels against the ground truth.
void MarkdownTargets(const ReportModel& m, std::ostringstream& md) {
  const std::vector<VariantResult>& results = m.results;
  md << "\n## Supervision targets and labels against the ground truth\n\nTrain split, before "
        "training (the internal "
        "candidate is the zero prediction); per dynamic cluster the target against the mean "
        "ground-truth residual flow of "
        "its points, m/frame (`teflow targets`, targets.json in each variant's folder). Statistics "
        "over clusters moving "
        "in the ground truth (≥ targets.moving_threshold); not moving = clusters with a target "
        "whose truth is slower (label false positives, or slow objects).\n\n"
        "| variant | moving clusters | median EPE | mean EPE | median angle | median rel. "
        "magnitude error | > 1 m/frame | "
        "f2f change (truth) | no target | not moving | labels SA | labels DA | cluster purity |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const VariantResult& r : results) {
    const auto count = [&](const char* key) {
      const double v = Target(r, key);
      return std::isfinite(v) ? std::to_string(static_cast<long long>(v)) : std::string("–");
    };
    md << "| " << r.name << (r.oracle.empty() ? "" : " †") << " | " << count("targets.moving")
       << " | " << Fixed(Target(r, "targets.epe_median")) << " | "
       << Fixed(Target(r, "targets.epe_mean")) << " | "
       << (std::isfinite(Target(r, "targets.angle_median_deg"))
               ? Fixed(Target(r, "targets.angle_median_deg"), 1) + "°"
               : "–")
       << " | " << Percent(Target(r, "targets.magnitude_error_median")) << " | "
       << Percent(Target(r, "targets.share_over_1m")) << " | "
       << Fixed(Target(r, "targets.f2f_change")) << " ("
       << Fixed(Target(r, "targets.truth_f2f_change")) << ") | " << count("targets.without_target")
       << " | " << count("targets.not_moving") << " | "
       << Percent(Target(r, "labels.static_accuracy")) << " | "
       << Percent(Target(r, "labels.dynamic_accuracy")) << " | "
       << Percent(Target(r, "labels.cluster_purity")) << " |\n";
  }
  for (const VariantResult& r : results) {
    if (!r.targets_note.empty()) md << "\n* " << r.name << ": " << r.targets_note;
  }
  md << "\n";
}

std::string Markdown(const ReportModel& m) {
  std::ostringstream md;
  MarkdownHeader(m, md);
  MarkdownTable(m, md);
  MarkdownNotes(m, md);
  MarkdownTargets(m, md);
  return md.str();
}

// One row per variant: status, steps, times, ours and the paper's per column, the targets.
std::string Csv(const ReportModel& m) {
  const std::vector<ReportColumn>& columns = m.columns;
  const std::vector<std::string>& target_keys = m.target_keys;
  std::ostringstream csv;
  csv << "variant,status,steps,train_seconds,eval_seconds";
  for (const ReportColumn& col : columns) csv << "," << col.key() << "," << col.key() << ".paper";
  for (const std::string& key : target_keys) csv << "," << key;
  csv << ",oracle\n";
  for (const VariantResult& r : m.results) {
    csv << r.name << "," << (r.status == "ok" ? "ok" : "failed") << "," << r.steps << ","
        << r.train_seconds << "," << r.eval_seconds;
    for (const ReportColumn& col : columns)
      csv << "," << JsonNumber(Ours(r, col.key())) << "," << JsonNumber(Paper(r, col.key()));
    for (const std::string& key : target_keys) csv << "," << JsonNumber(Target(r, key));
    std::string oracle;
    for (const std::string& o : r.oracle) oracle += (oracle.empty() ? "" : " ") + o;
    csv << "," << oracle << "\n";
  }

  return csv.str();
}

// The same as JSON, with each row's weights and notes.
std::string Json(const ReportModel& m) {
  const ExperimentMeta& meta = m.meta;
  const std::vector<VariantResult>& results = m.results;
  const std::vector<ReportColumn>& columns = m.columns;
  const std::vector<std::string>& target_keys = m.target_keys;
  std::ostringstream js;
  js << "{\"experiment\": \"" << meta.name() << "\", \"paper_table\": \"" << meta.paper_table()
     << "\", \"profile\": \"" << m.plan.profile << "\", \"reference_variant\": \""
     << meta.reference_variant() << "\", \"variants\": [";
  for (std::size_t i = 0; i < results.size(); ++i) {
    const VariantResult& r = results[i];
    js << (i ? ", " : "") << "{\"name\": \"" << r.name
       << "\", \"ok\": " << (r.status == "ok" ? "true" : "false") << ", \"steps\": " << r.steps
       << ", \"ranks\": " << r.ranks << ", \"train_seconds\": " << JsonNumber(r.train_seconds)
       << ", \"ours\": {";
    for (std::size_t k = 0; k < columns.size(); ++k)
      js << (k ? ", " : "") << "\"" << columns[k].key()
         << "\": " << JsonNumber(Ours(r, columns[k].key()));
    js << "}, \"paper\": {";
    for (std::size_t k = 0; k < columns.size(); ++k)
      js << (k ? ", " : "") << "\"" << columns[k].key()
         << "\": " << JsonNumber(Paper(r, columns[k].key()));
    js << "}, \"targets\": {";
    for (std::size_t k = 0; k < target_keys.size(); ++k)
      js << (k ? ", " : "") << "\"" << target_keys[k]
         << "\": " << JsonNumber(Target(r, target_keys[k]));
    js << "}, \"weights\": " << JsonString(r.weights)
       << ", \"targets_note\": " << JsonString(r.targets_note)
       << ", \"paper_withheld\": " << JsonString(r.paper_withheld) << ", \"oracle\": [";
    for (std::size_t k = 0; k < r.oracle.size(); ++k)
      js << (k ? ", " : "") << JsonString(r.oracle[k]);
    js << "]}";
  }
  js << "]}\n";
  return js.str();
}

}  // namespace

ExperimentReport BuildReport(const ExperimentPlan& plan,
                             const std::vector<VariantResult>& results) {
  const ReportModel model(plan, results);
  return {Markdown(model), Csv(model), Json(model)};
}

}  // namespace teflow
