// formsim sweep: a study is a base scenario, a grid over `section.key`
// values and a set of seeds; it expands into runs with stable ids.
//
// The study file is an MRPT-style .ini, strict like every formsim config
// (config/studies/reference_study.ini documents every key):
//
//   [study]   base = scenario .ini (relative to the study file), seeds
//   [fixed]   section.key = value        applied to every run
//   [grid]    section.key = v1, v2, ...  one axis per key
//   [report]  x, line, metrics, plots    how report.md groups the cells
//
// A key in [fixed] or [grid] whose section is `followers` applies to every
// follower listed in the scenario's [scenario] followers (e.g.
// `followers.estimator = svsf, ekf, raw` varies the estimator of all
// followers together). Grid values are separated by commas, or by `|` when
// a value itself holds commas (a list key).
//
// Expansion order: cells in odometer order over the axes as written, the
// first axis slowest; within a cell the seeds in the order given. Run index
// i = cell * seeds + seed position. Every run's overrides are: the sweep's
// output defaults (all per-run files off except summary.json), then [fixed],
// then the cell's grid values, each `followers.` key expanded in place.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "formsim/core/params.h"

namespace formsim::sweep {

/// A study's documented limits, checked before anything runs (the
/// reference study states them where the keys are).
/// The largest seed: formsim --seed's (every seed a study gives is one
/// formsim takes, so any run can be repeated alone).
inline constexpr std::int64_t kMaxSeed =
    std::numeric_limits<std::int64_t>::max();
/// Grid cells: each is checked against the scenario loader before any run
/// (tens of milliseconds per cell).
inline constexpr std::size_t kMaxCells = 10000;
/// Runs (cells x seeds): a study is held in memory with every run's key.
inline constexpr std::size_t kMaxRuns = 100000;

/// [study]
struct StudyParams {
  std::string name;             ///< default: the study file's stem
  std::string base;             ///< base scenario, relative to the study file
  std::string seeds;            ///< "1..20", "1, 5, 9", "1..5, 10"
  std::int64_t seed_count = 0;  ///< alternative to `seeds`
  std::int64_t first_seed = 1;
  void visit(params::Visitor& v);
};

/// [report]
struct ReportParams {
  std::string x;     ///< grid key on the x axis (default: the first)
  std::string line;  ///< grid key drawn as lines (default: the second; none)
  std::vector<std::string> metrics{"rms_error_m", "settle_time_s"};
  bool plots = true;
  void visit(params::Visitor& v);
};

/// The formation figures a report can aggregate (see report.h).
const std::vector<std::string>& reportMetrics();

struct Axis {
  std::string key;  ///< as written, e.g. "link.position_noise_m"
  std::vector<std::string> values;
};

struct Cell {
  std::vector<std::size_t> level;      ///< value index per axis
  std::vector<std::string> overrides;  ///< "section.key=value", expanded
};

struct Run {
  std::size_t index = 0;  ///< position in the study (the CSV row order)
  std::size_t cell = 0;
  std::int64_t seed = 0;
  std::string key;  ///< canonical text of everything that defines the run
  std::string id;   ///< 16 hex digits: FNV-1a 64 of `key`
};

struct Study {
  std::string source;     ///< the study file as given
  std::string base_path;  ///< the base scenario, resolved
  StudyParams study;
  ReportParams report;
  std::vector<std::pair<std::string, std::string>> fixed;
  std::vector<Axis> grid;
  std::vector<std::int64_t> seeds;
  std::vector<Cell> cells;
  std::vector<Run> runs;
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t x_axis = npos;     ///< index into grid, npos without a grid
  std::size_t line_axis = npos;  ///< npos: one line
};

/// Whether `name` may be a study name: 1 to 100 characters from
/// [A-Za-z0-9_.-], not starting with '.' (no '/', no "..": the name is a
/// directory under the output root).
bool validStudyName(const std::string& name);

/// Reads and validates a study: its size against kMaxCells and kMaxRuns
/// (without overflow), then every cell's overrides applied to the base
/// scenario and checked by the scenario loader, before anything runs.
/// Throws InputError naming the study file, section, key, value and limit.
Study loadStudy(const std::string& path);

/// Parses a seeds spec: comma-separated seeds in [0, kMaxSeed] and
/// inclusive ranges A..B, at most kMaxRuns seeds in all, each once.
/// Throws InputError(where, "study", "seeds", spec, ...).
std::vector<std::int64_t> parseSeeds(const std::string& spec,
                                     const std::string& where);

/// Splits a grid value list: on '|' if present, else on ','; trimmed.
std::vector<std::string> splitValues(const std::string& list);

/// FNV-1a 64-bit hash of `s` as 16 lower-case hex digits.
std::string hashHex(const std::string& s);

/// The per-run outputs the sweep turns off (first in every run's
/// overrides; [fixed] may turn them back on).
const std::vector<std::string>& outputDefaults();

/// Writes config/studies/reference_study.ini: every key with unit, default
/// and doc; itself a valid study (run from config/studies/).
void writeStudyReference(std::ostream& os);

}  // namespace formsim::sweep
