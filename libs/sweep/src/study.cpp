#include "formsim/sweep/study.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/run/run.h"

namespace fs = std::filesystem;

namespace formsim::sweep {

void StudyParams::visit(params::Visitor& v) {
  static const std::string max_seed = std::to_string(kMaxSeed);
  static const std::string runs = std::to_string(kMaxRuns);
  static const std::string seeds_doc =
      "master seeds of every cell: comma-separated integers from 0 to " +
      max_seed +
      " (formsim --seed's range) and inclusive ranges A..B (e.g. 1..20), "
      "each seed once, at most " +
      runs + " seeds (and cells x seeds at most " + runs +
      " runs); required unless seed_count > 0";
  static const std::string first_doc =
      "first seed when seed_count > 0; the last, first_seed + seed_count - "
      "1, at most " +
      max_seed;
  v.text("name", name,
         "study name (report title, output directory out/<name>): "
         "characters [A-Za-z0-9_.-], not starting with '.'; empty: the study "
         "file's name without .ini");
  v.text("base", base,
         "required: the base scenario .ini, relative to this study file");
  v.text("seeds", seeds, seeds_doc.c_str());
  v.integer("seed_count", seed_count, "-",
            "alternative to seeds: this many consecutive seeds from "
            "first_seed (0: use seeds)",
            params::Range::closed(0, static_cast<double>(kMaxRuns)));
  v.integer("first_seed", first_seed, "-", first_doc.c_str(),
            params::Range::nonNegative());
}

const std::vector<std::string>& reportMetrics() {
  static const std::vector<std::string> m{
      "rms_error_m",   "steady_rms_error_m", "max_error_m", "final_error_m",
      "settle_time_s", "min_clearance_m",    "collisions",  "collision_free",
      "stuck_time_s",  "deadlocks"};
  return m;
}

void ReportParams::visit(params::Visitor& v) {
  v.text("x", x,
         "grid key on the x axis of the plots and the rows of the pivot "
         "tables; empty: the first grid key");
  v.text("line", line,
         "grid key drawn as one line per value (columns of the pivot tables); "
         "empty: the second grid key if any; none: a single line");
  v.textList("metrics", metrics,
             "formation figures to tabulate and plot, from: rms_error_m, "
             "steady_rms_error_m, max_error_m, final_error_m, settle_time_s, "
             "min_clearance_m, collisions, collision_free, stuck_time_s, "
             "deadlocks (see docs/robustness.md)");
  v.flag("plots", plots,
         "make one PNG per metric with gnuplot (mean and 95 % CI: a band "
         "over numeric values, error bars at named ones)");
}

const std::vector<std::string>& outputDefaults() {
  static const std::vector<std::string> d{
      "output.metrics_csv=false", "output.trajectories_csv=false",
      "output.plots=false",       "output.rawlog=false",
      "output.simplemap=false",   "output.gridmap=false",
      "output.octomap=false",     "output.scene3d=false",
      "output.animation=false"};
  return d;
}

std::string hashHex(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::vector<std::string> splitValues(const std::string& list) {
  const char sep = list.find('|') != std::string::npos ? '|' : ',';
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(list);
  while (std::getline(is, cur, sep)) out.push_back(config::trim(cur));
  if (!list.empty() && list.back() == sep) out.emplace_back();
  if (list.empty()) out.emplace_back();
  return out;
}

namespace {

bool parseInt(const std::string& text, std::int64_t& out) {
  const std::string s = config::trim(text);
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno == ERANGE) return false;
  out = v;
  return true;
}

[[noreturn]] void badSeeds(const std::string& where, const std::string& spec,
                           const std::string& why) {
  throw InputError(
      where, "study", "seeds", spec,
      "comma-separated seeds from 0 to " + std::to_string(kMaxSeed) +
          " and ranges A..B with A <= B, at most " + std::to_string(kMaxRuns) +
          " seeds, e.g. 1..20 or 1, 5, 9 (" + why + ")");
}

/// One entry of a seeds spec, the seed A or the range A..B, as [a, b].
std::pair<std::int64_t, std::int64_t> seedEntry(const std::string& tok,
                                                const std::string& where,
                                                const std::string& spec) {
  const std::string integer =
      "an integer from 0 to " + std::to_string(kMaxSeed);
  const auto dots = tok.find("..");
  std::int64_t a = 0, b = 0;
  if (dots == std::string::npos) {
    if (!parseInt(tok, a))
      badSeeds(where, spec, "'" + tok + "' is not " + integer);
    b = a;
  } else if (!parseInt(tok.substr(0, dots), a) ||
             !parseInt(tok.substr(dots + 2), b)) {
    badSeeds(where, spec,
             "'" + tok + "' is not a range A..B of integers from 0 to " +
                 std::to_string(kMaxSeed));
  }
  if (a < 0)
    badSeeds(where, spec, "seed " + std::to_string(a) + " is negative");
  if (b < a) badSeeds(where, spec, "range " + tok + " is empty");
  return {a, b};
}

}  // namespace

std::vector<std::int64_t> parseSeeds(const std::string& spec,
                                     const std::string& where) {
  std::vector<std::int64_t> out;
  std::istringstream is(spec);
  std::string tok;
  while (std::getline(is, tok, ',')) {
    tok = config::trim(tok);
    if (tok.empty()) badSeeds(where, spec, "an empty entry");
    const auto [a, b] = seedEntry(tok, where, spec);
    // 0 <= a <= b: b - a + 1 fits in 64 unsigned bits, and a + k <= b.
    const std::uint64_t count = static_cast<std::uint64_t>(b - a) + 1;
    if (count > kMaxRuns - out.size())
      badSeeds(where, spec, "more than " + std::to_string(kMaxRuns) + " seeds");
    for (std::uint64_t k = 0; k < count; ++k)
      out.push_back(a + static_cast<std::int64_t>(k));
  }
  if (out.empty()) badSeeds(where, spec, "no seed");
  std::vector<std::int64_t> sorted = out;
  std::sort(sorted.begin(), sorted.end());
  const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
  if (dup != sorted.end())
    badSeeds(where, spec, "seed " + std::to_string(*dup) + " is given twice");
  return out;
}

namespace {

struct Entry {
  std::string study_section;  // "fixed" or "grid"
  std::string key;            // as written: section.key
  std::string section, name;  // split at the last dot
};

Entry splitKey(const std::string& where, const std::string& study_section,
               const std::string& key, const std::string& value) {
  const auto dot = key.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == key.size())
    throw InputError(where, study_section, key, value,
                     "a key of the form SECTION.KEY (e.g. "
                     "link.position_noise_m, or followers.estimator for "
                     "every follower)");
  return {study_section, key, config::trim(key.substr(0, dot)),
          config::trim(key.substr(dot + 1))};
}

bool isFollowers(const Entry& e) {
  return config::lower(e.section) == "followers";
}

struct Override {
  std::string section, name, value;
  std::size_t entry;  // index into the entries, or npos for the defaults
};

/// [grid] KEY = LIST as an axis: at most kMaxCells values (counted before
/// they are split), none empty unless separated by '|', each once.
Axis parseAxis(const std::string& path, const std::string& key,
               const std::string& list) {
  const char sep = list.find('|') != std::string::npos ? '|' : ',';
  const std::size_t n =
      static_cast<std::size_t>(std::count(list.begin(), list.end(), sep)) + 1;
  if (n > kMaxCells)
    throw InputError(path, "grid", key, list,
                     "at most " + std::to_string(kMaxCells) +
                         " values (a grid of at most " +
                         std::to_string(kMaxCells) + " cells; this key has " +
                         std::to_string(n) + ")");
  Axis ax{key, splitValues(list)};
  std::set<std::string> seen;
  for (const auto& v : ax.values) {
    if (v.empty() && sep == ',')
      throw InputError(path, "grid", key, list,
                       "a list of values separated by commas (an empty "
                       "value needs the '|' separator: a | | b)");
    if (!seen.insert(v).second)
      throw InputError(path, "grid", key, list,
                       "distinct values ('" + v + "' is given twice)");
  }
  return ax;
}

/// seed_count consecutive seeds from first_seed, the last at most kMaxSeed
/// (seed_count is in [1, kMaxRuns] by its range, first_seed >= 0).
std::vector<std::int64_t> consecutiveSeeds(const StudyParams& sp,
                                           const std::string& path) {
  const std::int64_t highest_first = kMaxSeed - (sp.seed_count - 1);
  if (sp.first_seed > highest_first)
    throw InputError(
        path, "study", "first_seed", std::to_string(sp.first_seed),
        "a first seed of at most " + std::to_string(highest_first) +
            " with seed_count = " + std::to_string(sp.seed_count) +
            " (the last seed, first_seed + seed_count - 1, must be at most " +
            std::to_string(kMaxSeed) + ", formsim --seed's largest)");
  std::vector<std::int64_t> out;
  for (std::int64_t i = 0; i < sp.seed_count; ++i)
    out.push_back(sp.first_seed + i);
  return out;
}

std::vector<std::int64_t> studySeeds(const StudyParams& sp,
                                     const std::string& path) {
  if (sp.seed_count > 0 && !sp.seeds.empty())
    throw InputError(path, "study", "seed_count", std::to_string(sp.seed_count),
                     "either seeds or seed_count, not both");
  if (sp.seed_count > 0) return consecutiveSeeds(sp, path);
  if (!sp.seeds.empty()) return parseSeeds(sp.seeds, path);
  throw InputError(path, "study", "seeds", "",
                   "the seeds of every cell: seeds = 1..20 (or a list), or "
                   "seed_count = N with first_seed");
}

/// The number of cells, at most kMaxCells (checked axis by axis: the
/// product never overflows), and cells x seeds at most kMaxRuns.
/// `lists` are the grid's value lists as written.
std::size_t checkStudySize(const Study& st,
                           const std::vector<std::string>& lists,
                           const std::string& path) {
  std::size_t cells = 1;
  for (std::size_t a = 0; a < st.grid.size(); ++a) {
    const std::size_t n = st.grid[a].values.size();
    if (cells > kMaxCells / n)
      throw InputError(path, "grid", st.grid[a].key, lists[a],
                       "a grid of at most " + std::to_string(kMaxCells) +
                           " cells (the keys up to this one make " +
                           std::to_string(cells) + " x " + std::to_string(n) +
                           ")");
    cells *= n;
  }
  const std::size_t seeds = st.seeds.size();
  if (cells > kMaxRuns / seeds) {
    const bool count = st.study.seed_count > 0;
    throw InputError(
        path, "study", count ? "seed_count" : "seeds",
        count ? std::to_string(st.study.seed_count) : st.study.seeds,
        "at most " + std::to_string(kMaxRuns) +
            " runs per study (cells x seeds = " + std::to_string(cells) +
            " x " + std::to_string(seeds) + " = " +
            std::to_string(cells * seeds) + ")");
  }
  return cells;
}

}  // namespace

bool validStudyName(const std::string& name) {
  if (name.empty() || name.size() > 100 || name[0] == '.') return false;
  for (const char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' ||
          c == '-'))
      return false;
  return true;
}

Study loadStudy(const std::string& path) {
  Study st;
  st.source = path;
  auto doc = config::IniDocument::fromFile(path);
  config::load(doc, "study", st.study);
  config::load(doc, "report", st.report);

  std::vector<Entry> entries;
  std::vector<std::string> entry_values;  // the fixed values ("" for grid)
  doc.markKnown("fixed");
  for (const auto& k : doc.keys("fixed")) {
    const std::string v = doc.take("fixed", k).value_or("");
    entries.push_back(splitKey(path, "fixed", k, v));
    entry_values.push_back(v);
    st.fixed.emplace_back(k, v);
  }
  const std::size_t first_grid = entries.size();
  std::vector<std::string> grid_lists;
  doc.markKnown("grid");
  for (const auto& k : doc.keys("grid")) {
    const std::string list = doc.take("grid", k).value_or("");
    entries.push_back(splitKey(path, "grid", k, list));
    entry_values.emplace_back();
    Axis ax = parseAxis(path, k, list);
    for (const auto& a : st.grid)
      if (config::lower(a.key) == config::lower(k))
        throw InputError(path, "grid", k, list, "each grid key once");
    st.grid.push_back(std::move(ax));
    grid_lists.push_back(list);
  }
  doc.checkAllConsumed({"study", "fixed", "grid", "report"});
  st.seeds = studySeeds(st.study, path);
  const std::size_t n_cells = checkStudySize(st, grid_lists, path);

  // Base scenario.
  if (st.study.base.empty())
    throw InputError(path, "study", "base", "",
                     "the base scenario .ini, relative to the study file");
  {
    fs::path b(st.study.base);
    if (b.is_relative()) b = fs::path(path).parent_path() / b;
    st.base_path = b.lexically_normal().string();
  }
  std::string base_bytes;
  try {
    base_bytes = config::readConfigText(st.base_path);
  } catch (const InputError& e) {
    throw InputError(path, "study", "base", st.study.base,
                     "a readable scenario .ini (" + st.base_path + ": " +
                         e.expected() + ")");
  }
  {
    // The name becomes a directory under the output root (out/<name>):
    // confined to a plain file name.
    const bool from_file = st.study.name.empty();
    if (from_file) st.study.name = fs::path(path).stem().string();
    if (!validStudyName(st.study.name))
      throw InputError(path, "study", "name", st.study.name,
                       std::string("a study name of 1 to 100 characters "
                                   "from [A-Za-z0-9_.-], not starting with "
                                   "'.' (it names the output directory)") +
                           (from_file ? "; the default is the study file's "
                                        "name, so set [study] name"
                                      : ""));
  }

  // Report axes.
  const auto findAxis = [&](const std::string& key, const char* what) {
    for (std::size_t i = 0; i < st.grid.size(); ++i)
      if (config::lower(st.grid[i].key) == config::lower(key)) return i;
    std::string keys;
    for (const auto& a : st.grid) keys += (keys.empty() ? "" : ", ") + a.key;
    throw InputError(path, "report", what, key,
                     "one of the grid keys (" +
                         (keys.empty() ? std::string("there are none") : keys) +
                         ")");
  };
  if (!st.report.x.empty())
    st.x_axis = findAxis(st.report.x, "x");
  else if (!st.grid.empty())
    st.x_axis = 0;
  if (config::lower(st.report.line) == "none") {
    st.line_axis = Study::npos;
  } else if (!st.report.line.empty()) {
    st.line_axis = findAxis(st.report.line, "line");
  } else {
    for (std::size_t i = 0; i < st.grid.size(); ++i)
      if (i != st.x_axis) {
        st.line_axis = i;
        break;
      }
  }
  if (st.line_axis != Study::npos && st.line_axis == st.x_axis)
    throw InputError(
        path, "report", "line", st.report.line,
        "a grid key other than x (" + st.grid[st.x_axis].key + ")");
  for (const auto& m : st.report.metrics)
    if (std::find(reportMetrics().begin(), reportMetrics().end(), m) ==
        reportMetrics().end()) {
      std::string all;
      for (const auto& n : reportMetrics())
        all += (all.empty() ? "" : ", ") + n;
      throw InputError(path, "report", "metrics", m, "one of: " + all);
    }

  // Cells, in odometer order (first axis slowest), each validated.
  const std::string base_hash = hashHex(base_bytes);
  std::vector<std::size_t> level(st.grid.size(), 0);
  for (std::size_t c = 0; c < n_cells; ++c) {
    std::vector<Override> ovs;
    for (const auto& d : outputDefaults()) {
      const auto eq = d.find('='), dot = d.find('.');
      ovs.push_back({d.substr(0, dot), d.substr(dot + 1, eq - dot - 1),
                     d.substr(eq + 1), Study::npos});
    }
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const std::string& v =
          e < first_grid
              ? entry_values[e]
              : st.grid[e - first_grid].values[level[e - first_grid]];
      ovs.push_back({entries[e].section, entries[e].name, v, e});
    }
    const auto spec = [](const Override& o) {
      return o.section + "." + o.name + "=" + o.value;
    };
    const auto rethrow = [&](const InputError& err,
                             const std::vector<Override>& list) -> void {
      // Name the study entry that caused it: the last one that set this
      // section (and key), as later overrides win.
      const std::string sec = config::lower(err.section());
      const std::string key = config::lower(err.key());
      for (std::size_t i = list.size(); i-- > 0;) {
        const Override& o = list[i];
        if (o.entry == Study::npos || config::lower(o.section) != sec ||
            (!key.empty() && config::lower(o.name) != key))
          continue;
        const Entry& en = entries[o.entry];
        throw InputError(path, en.study_section, en.key, o.value,
                         "a value the base scenario " + st.base_path +
                             " accepts (" + err.what() + ")");
      }
      throw InputError(path, "study", "base", st.study.base,
                       std::string("a valid scenario (") + err.what() + ")");
    };
    // followers.KEY: to every follower of this cell's scenario.
    std::vector<std::string> plain;
    for (const auto& o : ovs)
      if (o.entry == Study::npos || !isFollowers(entries[o.entry]))
        plain.push_back(spec(o));
    std::vector<std::string> names;
    try {
      const auto cfg = run::loadRunConfig(st.base_path, plain, nullptr);
      for (const auto& f : cfg.scenario.followers) names.push_back(f.name);
    } catch (const InputError& err) {
      rethrow(err, ovs);
    }
    std::vector<Override> expanded;
    for (const auto& o : ovs) {
      if (o.entry == Study::npos || !isFollowers(entries[o.entry])) {
        expanded.push_back(o);
        continue;
      }
      for (const auto& n : names) {
        if (config::lower(n) == "followers")
          throw InputError(st.base_path, "scenario", "followers", n,
                           "follower names other than 'followers' (the "
                           "study's followers.KEY means every follower)");
        expanded.push_back({n, o.name, o.value, o.entry});
      }
    }
    // Two grid axes setting the same key would make one of them void.
    for (std::size_t i = 0; i < expanded.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const Override &a = expanded[i], &b = expanded[j];
        if (a.entry == Study::npos || b.entry == Study::npos ||
            a.entry < first_grid || b.entry < first_grid || a.entry == b.entry)
          continue;
        if (config::lower(a.section) == config::lower(b.section) &&
            config::lower(a.name) == config::lower(b.name))
          throw InputError(path, "grid", entries[a.entry].key, "",
                           "grid keys that set different scenario keys (" +
                               a.section + "." + a.name + " is also set by " +
                               entries[b.entry].key + ")");
      }
    Cell cell;
    cell.level = level;
    for (const auto& o : expanded) cell.overrides.push_back(spec(o));
    try {
      const std::int64_t seed0 = st.seeds.front();
      (void)run::loadRunConfig(st.base_path, cell.overrides, &seed0);
    } catch (const InputError& err) {
      rethrow(err, expanded);
    }
    st.cells.push_back(std::move(cell));
    for (std::size_t a = st.grid.size(); a-- > 0;) {
      if (++level[a] < st.grid[a].values.size()) break;
      level[a] = 0;
    }
  }

  // Runs: cell-major, seeds in the order given.
  for (std::size_t c = 0; c < st.cells.size(); ++c)
    for (const auto seed : st.seeds) {
      Run r;
      r.index = st.runs.size();
      r.cell = c;
      r.seed = seed;
      std::string key = "formsim-sweep run 1\nbase-fnv1a64 " + base_hash + "\n";
      for (const auto& o : st.cells[c].overrides) key += "set " + o + "\n";
      key += "seed " + std::to_string(seed) + "\n";
      r.id = hashHex(key);
      r.key = std::move(key);
      st.runs.push_back(std::move(r));
    }
  return st;
}

void writeStudyReference(std::ostream& os) {
  config::IniWriter w(os);
  w.comment(
      "formsim-sweep reference study: every section and key, with its unit,\n"
      "[default] and what it does. Generated by\n"
      "  formsim-sweep --write-reference config/studies/reference_study.ini\n"
      "Do not edit: change libs/sweep instead. This file is itself a valid\n"
      "study (4 cells x 3 seeds of a 20 s kinematic run):\n"
      "  formsim-sweep config/studies/reference_study.ini --out out/ref\n"
      "Runs execute in parallel processes (--jobs N) or MPI ranks (mpirun),\n"
      "are resumable (out/runs/<id>/result.json), and give results.csv and\n"
      "report.md (see docs/robustness.md).");
  StudyParams sp;
  sp.base = "../seed_rounded_lyapunov.ini";
  sp.seeds = "1..3";
  w.section("study",
            "The study: its base scenario and the seeds of every cell.");
  sp.visit(w);
  w.section(
      "fixed",
      "Overrides applied to every run, as SECTION.KEY = VALUE (what\n"
      "formsim --set takes), before the grid values. Free keys: any key\n"
      "the base scenario accepts; followers.KEY sets KEY in every\n"
      "follower's section. The sweep first turns off every per-run output\n"
      "but summary.json (output.metrics_csv, trajectories_csv, plots,\n"
      "rawlog, simplemap, gridmap, octomap, scene3d, animation = false);\n"
      "set them here to get them in out/runs/<id>/.");
  os << "scenario.duration_s = 20          // example: shorter runs\n"
        "scenario.backend    = kinematic   // example: ideal unicycles\n";
  w.section("grid",
            "The grid: one axis per SECTION.KEY = v1, v2, ... (separate the\n"
            "values with '|' when a value holds commas). Every combination of\n"
            "values is a cell, run once per seed; the first key varies\n"
            "slowest. followers.KEY varies KEY of every follower together.\n"
            "Every cell is checked against the base scenario before any run.\n"
            "At most " +
                std::to_string(kMaxCells) + " cells, and at most " +
                std::to_string(kMaxRuns) + " runs (cells x seeds).");
  os << "link.position_noise_m = 0, 0.05   // example: m\n"
        "followers.estimator   = svsf, raw // example\n";
  ReportParams rp;
  w.section("report", "How report.md groups the cells (mean and 95 % CI).");
  rp.visit(w);
}

}  // namespace formsim::sweep
