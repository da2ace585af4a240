// formsim io: overlaying several runs (formsim-compare).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace formsim::io {

struct CompareOptions {
  std::vector<std::string> runs;    ///< formsim output directories
  std::vector<std::string> labels;  ///< one per run, or empty: scenario names
  std::string out_dir;
  std::string preset = "screen";  ///< screen | paper ([plots] preset)
};

/// The largest summary.json or metrics.csv compareRuns reads (64 MiB): a
/// larger one is refused (InputError naming the file and the cap).
inline constexpr std::uintmax_t kMaxCompareInputBytes = 64ull << 20;

/// Reads each run's summary.json and metrics.csv and writes into out_dir:
/// comparison.md and comparison.csv (every follower's summary figures per
/// run, with its stuck time, deadlocks, deadlock time and the avoidance
/// filters that declared them; a figure the summary does not hold is an
/// empty cell), compare_errors.{png,pdf,svg} (|e| on a log scale with the
/// largest settle threshold of the runs, and the heading error) and
/// compare_velocity.{png,pdf,svg} (the followers' commanded v and w, with
/// the Burger limits), and compare.gp that re-makes them. Curves are
/// decimated per pixel column keeping each column's min and max. Text
/// cells are escaped: CSV per RFC 4180, Markdown with '|' as "\|" and line
/// breaks as spaces.
/// Throws InputError for bad input (a run that is not a directory or not a
/// formsim output, a summary.json or metrics.csv that is not a regular
/// file, larger than kMaxCompareInputBytes or malformed, labels not one per
/// run, out_dir inside or equal to a run), before anything is written;
/// OutputError if a file cannot be written. Returns false (message on
/// stderr) if gnuplot failed: the tables and the script are written anyway.
bool compareRuns(const CompareOptions& opt);

}  // namespace formsim::io
