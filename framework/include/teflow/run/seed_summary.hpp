// teflow/run/seed_summary.hpp — several runs of one experiment (seeds, or any repetitions) read
// from their report.json files and summarised on one metric key: every variant's value per run, the
// mean and the sample standard deviation (n − 1), the paper's value, and every ordering the paper's
// values imply between two variants, marked held or not held.
//
// The rule (the cpu-profile issue): the paper ranks a before b when paper(a) < paper(b) (lower is
// better, as for the EPE metrics); the ordering is *held* when mean(a) < mean(b) and the gap
// mean(b) − mean(a) exceeds the larger of the two standard deviations. A variant with one run has
// no sd of its own: it is judged against `noise_sd` (the seed spread measured for the profile,
// given by the caller; 0 by default, so that one run holds an ordering when its values are
// ordered). A variant whose value is missing in some run (failed, or the key absent) is summarised
// over the runs that have it and its orderings are not judged ("no value").
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API SeedVariant {
  std::string name;
  std::vector<double> values;  ///< per run, NaN where the run has no value
  double mean = 0, sd = 0;     ///< over the finite values (NaN when none)
  int runs = 0;                ///< finite values
  double paper = 0;            ///< NaN when the paper has none
};

struct TEFLOW_API SeedOrdering {
  std::string better, worse;  ///< the paper: better < worse on the key
  bool judged = false;        ///< both variants have a value in every run
  bool held = false;
  double gap = 0;        ///< mean(worse) − mean(better)
  double larger_sd = 0;  ///< of the two variants' sds (noise_sd for a variant with one run)
};

struct TEFLOW_API SeedSummary {
  std::string experiment, key;
  std::vector<std::string>
      runs;  ///< column heading of each run (the path component that differs; a run's first part)
  std::vector<SeedVariant> variants;
  std::vector<SeedOrdering> orderings;
  int held = 0, judged = 0;
  double noise_sd = 0;  ///< the sd a variant with one run is judged against
};

/// Reads the runs (at least one; all of the same experiment and profile, else a ConfigError naming
/// the file) and summarises `key` (e.g. bucketed_epe.dynamic.mean). Each run is a report.json, or
/// several joined with '+' (a.json+b.json: one seed run in parts with `teflow-run --only`; a
/// variant in two parts is refused); a string naming an existing file is always that one file.
/// Variants in order of first appearance, or `only`'s names in its order (a name no report has is
/// a ConfigError listing those it has); a variant missing from a run counts as no value there.
/// `noise_sd` (≥ 0, else a ConfigError) stands in for the sd of a variant with one run when an
/// ordering is judged.
TEFLOW_API SeedSummary SummarizeReports(const std::vector<std::string>& runs,
                                        const std::string& key,
                                        double noise_sd = 0,
                                        const std::vector<std::string>& only = {});

/// Markdown: the table (variant, each run, mean ± sd, paper) and the orderings with held / not
/// held.
TEFLOW_API std::string SeedSummaryMarkdown(const SeedSummary& summary);

}  // namespace teflow
