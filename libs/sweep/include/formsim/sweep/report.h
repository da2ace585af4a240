// formsim sweep: results.csv and the report.
//
// Formation figures of one run (over its followers f):
//   rms_error_m         sqrt(mean_f rms_f^2): the RMS over every follower's
//                       samples (all followers have the same tick count)
//   steady_rms_error_m  the same over the steady RMS errors, only if every
//                       follower settled
//   max_error_m         max_f max error
//   final_error_m       max_f final error
//   settle_time_s       max_f settle time: the formation has settled when its
//                       last follower has; none if any follower never settled
//   min_clearance_m     min_f minimum clearance (none if nothing in reach)
//   collisions          contact onsets (ODE backend)
//
// The report aggregates a metric per grid cell over the runs where it is
// defined: mean and 95 % CI half-width t_{0.975, n-1} s / sqrt(n); a
// settle time is averaged over the runs that settled and the count of those
// is shown beside it ("never" if none did).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "formsim/sweep/runner.h"
#include "formsim/sweep/stats.h"
#include "formsim/sweep/study.h"

namespace formsim::sweep {

/// A formation metric of a run (a name of reportMetrics()); nullopt where it
/// is undefined (never settled, nothing in reach).
std::optional<double> formationMetric(const RunRecord& r,
                                      const std::string& metric);

/// results.csv: a header, then one row per run in run-index order.
/// Columns: run, id, each grid key, seed, the formation figures (settled:
/// 1/0), then per follower (in order of first appearance)
/// <name>.settle_time_s, .rms_error_m, .steady_rms_error_m, .max_error_m,
/// .final_error_m, .min_clearance_m. Numbers in shortest round-trip form;
/// an undefined value is empty. Wall times are left out: the file depends
/// only on the study and the seeds.
std::string resultsCsv(const Study& st, const std::vector<RunRecord>& records);

/// Per cell and metric: the statistics the report shows.
struct CellStat {
  std::size_t cell = 0;
  std::string metric;
  std::size_t runs = 0;  ///< runs in the cell
  MeanCI ci;             ///< over the runs where the metric is defined
};
std::vector<CellStat> cellStats(const Study& st,
                                const std::vector<RunRecord>& records);

/// Writes report.md, report.csv (the cell statistics) and, if the study
/// asks for plots, report.gp and one PNG per metric (and per combination
/// of the other grid keys) via gnuplot: the mean and its 95 % CI against
/// x, one series per line value. A numeric x (every value a number) is a
/// line with the CI as a band; a categorical one (names) is points with
/// the CI as error bars at 0, 1, 2, ... labelled with the names, the series
/// side by side. Returns false if gnuplot failed (the rest is written).
bool writeReport(const Study& st, const std::vector<RunRecord>& records,
                 const std::string& out_dir);

/// Writes `text` to `path` atomically (temporary file + rename).
void writeFileAtomic(const std::string& path, const std::string& text);

}  // namespace formsim::sweep
