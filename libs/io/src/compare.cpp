#include "formsim/io/compare.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/process.h"
#include "formsim/io/plots.h"
#include "formsim/io/summary.h"
#include "palette.h"
#include "png_bytes.h"

namespace fs = std::filesystem;

namespace formsim::io {

namespace {

struct Curve {
  std::vector<double> t, e, th, v, w;
};

/// What a follower's summary says of it being stuck. A summary.json
/// written before formsim recorded deadlocks holds none of it: then the
/// figures are nullopt (empty cells), never a made-up zero.
struct StuckFacts {
  std::optional<double> stuck_time_s, deadlock_time_s;
  std::optional<std::size_t> deadlocks;
  /// The avoidance filters named by the summary's deadlock events of this
  /// follower (deadlocks[].filter), distinct, in order, space-separated;
  /// empty if it had none or the summary has no deadlock list.
  std::string deadlock_filters;
};

struct RunData {
  std::string dir, label, scenario;
  nlohmann::json summary;
  std::vector<sim::FollowerResult> followers;
  std::vector<StuckFacts> stuck;        // per follower, same order
  std::map<std::string, Curve> curves;  // per follower name
  std::vector<std::string> order;       // follower names, first-seen order
};

/// Splits a CSV line (formsim's CSVs have no quoted fields).
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      f.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

/// The bytes of `p`, which must be a regular file of at most
/// kMaxCompareInputBytes (core's readBoundedFile: checked before it is
/// opened, and while it is read). `what` names what it should be, for the
/// messages.
std::string readBounded(const fs::path& p, const std::string& what) {
  using P = BoundedFile::Problem;
  const std::string path = p.string();
  BoundedFile f = readBoundedFile(path, kMaxCompareInputBytes);
  switch (f.problem) {
    case P::none:
      return std::move(f.text);
    case P::cannot_stat:
    case P::not_regular:
      throw InputError(path, "", "", "", what + " (a regular file)");
    case P::too_large:
      throw InputError(
          path, "", "", std::to_string(f.size) + " bytes",
          what + " of at most " + std::to_string(kMaxCompareInputBytes >> 20) +
              " MiB (" + std::to_string(kMaxCompareInputBytes) + " bytes)");
    case P::cannot_open:
      throw InputError(path, "", "", std::strerror(f.error),
                       what + " that can be read");
    case P::replaced:
    case P::cannot_read:
      break;
  }
  throw InputError(path, "", "",
                   std::strerror(f.problem == P::replaced ? EINVAL : f.error),
                   what + " (a regular file that can be read)");
}

/// A copy of a follower's summary record that followerFromJson reads even
/// from a summary written before the stuck and deadlock figures existed
/// (they are read apart, by stuckFacts).
nlohmann::json withStuckKeys(nlohmann::json fj) {
  for (const char* k : {"stuck_time_s", "deadlocks", "deadlock_time_s"})
    if (fj.is_object() && !fj.contains(k)) fj[k] = 0;
  return fj;
}

/// The summary's deadlock events, or nullptr if it has no such list (it
/// was written before formsim recorded deadlocks).
const nlohmann::json* deadlockEvents(const nlohmann::json& sum,
                                     const std::string& file) {
  const auto it = sum.find("deadlocks");
  if (it == sum.end()) return nullptr;
  if (!it->is_array())
    throw InputError(file, "", "deadlocks", it->dump(),
                     "an array of deadlock events");
  return &*it;
}

/// The follower `fj`'s stuck and deadlock figures as the summary holds
/// them. Throws nlohmann::json::exception if one is mistyped.
StuckFacts stuckFacts(const nlohmann::json& fj, const nlohmann::json* events) {
  StuckFacts s;
  if (fj.contains("stuck_time_s"))
    s.stuck_time_s = fj.at("stuck_time_s").get<double>();
  if (fj.contains("deadlocks"))
    s.deadlocks = fj.at("deadlocks").get<std::size_t>();
  if (fj.contains("deadlock_time_s"))
    s.deadlock_time_s = fj.at("deadlock_time_s").get<double>();
  if (!events) return s;
  std::vector<std::string> filters;
  const std::string name = fj.at("name").get<std::string>();
  for (const auto& e : *events) {
    if (e.at("follower").get<std::string>() != name) continue;
    const auto f = e.at("filter").get<std::string>();
    if (std::find(filters.begin(), filters.end(), f) == filters.end())
      filters.push_back(f);
  }
  for (std::size_t i = 0; i < filters.size(); ++i)
    s.deadlock_filters += (i ? " " : "") + filters[i];
  return s;
}

void readSummary(RunData& r, const fs::path& sp) {
  const std::string text = readBounded(sp, "formsim's summary.json");
  try {
    r.summary = nlohmann::json::parse(text);
    r.scenario = r.summary.at("scenario").get<std::string>();
    const nlohmann::json* events = deadlockEvents(r.summary, sp.string());
    for (const auto& fj : r.summary.at("followers")) {
      r.followers.push_back(followerFromJson(withStuckKeys(fj)));
      r.stuck.push_back(stuckFacts(fj, events));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(sp.string(), "", "", e.what(),
                     "formsim's summary.json (scenario, followers, "
                     "deadlocks)");
  }
}

void readMetrics(RunData& r, const fs::path& mp) {
  std::istringstream f(readBounded(mp, "formsim's metrics.csv"));
  std::string line;
  if (!std::getline(f, line))
    throw InputError(mp.string(), "", "", "an empty file",
                     "formsim's metrics.csv (a header line)");
  const auto head = fields(line);
  const auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end())
      throw InputError(mp.string(), "", "", "no column " + std::string(name),
                       "formsim's metrics.csv header");
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t ct = col("t_s"), cr = col("robot"), ce = col("error_m"),
                    cth = col("theta_e_rad"), cv = col("v_mps"),
                    cw = col("w_radps");
  const std::size_t need = std::max({ct, cr, ce, cth, cv, cw});
  std::size_t lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty()) continue;
    const auto v = fields(line);
    if (v.size() <= need)
      throw InputError(
          mp.string() + ":" + std::to_string(lineno), "", "", line,
          "a metrics.csv row of " + std::to_string(head.size()) + " fields");
    auto it = r.curves.find(v[cr]);
    if (it == r.curves.end()) {
      r.order.push_back(v[cr]);
      it = r.curves.emplace(v[cr], Curve{}).first;
    }
    try {
      Curve& c = it->second;
      c.t.push_back(std::stod(v[ct]));
      c.e.push_back(std::stod(v[ce]));
      c.th.push_back(std::stod(v[cth]));
      c.v.push_back(std::stod(v[cv]));
      c.w.push_back(std::stod(v[cw]));
    } catch (const std::exception&) {
      throw InputError(mp.string() + ":" + std::to_string(lineno), "", "", line,
                       "numbers in t_s, error_m, theta_e_rad, v_mps, "
                       "w_radps");
    }
  }
}

RunData readRun(const std::string& dir) {
  RunData r;
  r.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, "", "", dir, "a formsim output directory");
  const fs::path sp = fs::path(dir) / "summary.json";
  const fs::path mp = fs::path(dir) / "metrics.csv";
  if (!fs::exists(fs::symlink_status(sp, ec)))
    throw InputError(dir, "", "", "no summary.json",
                     "a formsim output directory (summary.json and "
                     "metrics.csv from a finished run)");
  if (!fs::exists(fs::symlink_status(mp, ec)))
    throw InputError(dir, "", "", "no metrics.csv",
                     "a formsim output directory with [output] metrics_csv "
                     "= true");
  readSummary(r, sp);
  readMetrics(r, mp);
  return r;
}

bool inside(const fs::path& p, const fs::path& dir) {
  const auto a = fs::weakly_canonical(p), b = fs::weakly_canonical(dir);
  auto ai = a.begin();
  for (auto bi = b.begin(); bi != b.end(); ++bi, ++ai)
    if (ai == a.end() || *ai != *bi) return false;
  return true;
}

std::string num(double v, const char* f = "%.6g") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// RFC 4180: a cell holding a comma, a quote, CR or LF is quoted, its
/// quotes doubled.
std::string csvCell(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// A Markdown table cell: '|' escaped as "\|", CR and LF as spaces.
std::string mdCell(const std::string& s) {
  std::string q;
  for (char c : s) {
    if (c == '|')
      q += "\\|";
    else
      q += c == '\r' || c == '\n' ? ' ' : c;
  }
  return q;
}

/// A column of the comparison tables: its heading in comparison.md
/// (nullptr: not in it) and whether it is right-aligned there, and its
/// name in comparison.csv.
struct Column {
  const char* md;
  bool right;
  const char* csv;
};

const Column kColumns[] = {
    {"run", false, "run"},
    {"scenario", false, "scenario"},
    {nullptr, false, "dir"},
    {"follower", false, "follower"},
    {"controller", false, "controller"},
    {"estimator", false, "estimator"},
    {nullptr, false, "settle_threshold_m"},
    {"settle [s]", true, "settle_time_s"},
    {"RMS [m]", true, "rms_error_m"},
    {"steady RMS [m]", true, "steady_rms_error_m"},
    {"max [m]", true, "max_error_m"},
    {"final [m]", true, "final_error_m"},
    {"RMS heading [rad]", true, "rms_heading_error_rad"},
    {"min clearance [m]", true, "min_clearance_m"},
    {"collisions", true, "collisions"},
    {"stuck [s]", true, "stuck_time_s"},
    {"deadlocks", true, "deadlocks"},
    {"deadlock time [s]", true, "deadlock_time_s"},
    {"deadlock filters", false, "deadlock_filters"},
};

/// A table cell as comparison.md and comparison.csv show it (unescaped).
struct Cell {
  std::string md, csv;
};
using Row = std::vector<Cell>;  // one Cell per kColumns entry

/// A figure: `md_format` in comparison.md, %.6g in comparison.csv; empty
/// if not finite.
Cell figure(double v, const char* md_format) {
  return {num(v, md_format), num(v)};
}
Cell figure(const std::optional<double>& v, const char* md_format) {
  return v ? figure(*v, md_format) : Cell{};
}
Cell text(const std::string& s) { return {s, s}; }

/// The row of follower `i` of run `r`.
Row followerRow(const RunData& r, std::size_t i) {
  const sim::FollowerResult& f = r.followers[i];
  const StuckFacts& s = r.stuck[i];
  const std::string settle =
      f.settle_time_s ? num(*f.settle_time_s, "%.2f") : "";
  const std::string deadlocks = s.deadlocks ? std::to_string(*s.deadlocks) : "";
  return {text(r.label),
          text(r.scenario),
          {"", r.dir},
          text(f.name),
          text(f.controller),
          text(f.estimator),
          {"", num(f.settle_threshold_m)},
          {settle.empty() ? "never" : settle, settle},
          figure(f.rms_error_m, "%.4f"),
          figure(f.steady_rms_error_m, "%.4f"),
          figure(f.max_error_m, "%.4f"),
          figure(f.final_error_m, "%.4f"),
          figure(f.rms_heading_error_rad, "%.4f"),
          figure(f.min_clearance_m, "%.3f"),
          text(std::to_string(f.collisions)),
          figure(s.stuck_time_s, "%.2f"),
          text(deadlocks),
          figure(s.deadlock_time_s, "%.2f"),
          text(s.deadlock_filters)};
}

std::string mdTable(const std::vector<Row>& rows) {
  std::string head = "|", rule = "|";
  for (const Column& c : kColumns)
    if (c.md) {
      head += std::string(" ") + c.md + " |";
      rule += c.right ? "---:|" : "---|";
    }
  std::string md = head + "\n" + rule + "\n";
  for (const Row& row : rows) {
    md += "|";
    for (std::size_t k = 0; k < row.size(); ++k)
      if (kColumns[k].md) md += " " + mdCell(row[k].md) + " |";
    md += "\n";
  }
  return md;
}

std::string csvTable(const std::vector<Row>& rows) {
  std::string csv;
  for (const Column& c : kColumns)
    csv += (csv.empty() ? "" : ",") + std::string(c.csv);
  csv += "\n";
  for (const Row& row : rows) {
    for (std::size_t k = 0; k < row.size(); ++k)
      csv += (k ? "," : "") + csvCell(row[k].csv);
    csv += "\n";
  }
  return csv;
}

/// Dash types of the followers, by position.
constexpr int kDashTypes[] = {1, 2, 4, 5, 3};

/// The plots' page for a preset: sizes, margins, where the panels sit, and
/// the time axis.
struct Page {
  bool paper = false;
  double W = 0, H = 0, dpi = 0;            ///< size [px] at dpi
  double font = 0, lw = 0;                 ///< font size [pt], line width
  double l = 0, rr = 0, top = 0, bot = 0;  ///< the panels' box [screen]
  double t0 = 0, t1 = 1;
};

/// The page for `n_runs` runs of at most `most` followers each.
Page pageOf(bool paper, std::size_t n_runs, std::size_t most) {
  Page pg;
  pg.paper = paper;
  pg.W = paper ? 1050 : 1000, pg.dpi = paper ? 300 : 96;
  pg.font = paper ? 8 : 12, pg.lw = paper ? 1.0 : 1.5;
  pg.l = paper ? 0.17 : 0.11, pg.rr = paper ? 0.94 : 0.76;
  const double h = paper ? 1.6 : 1.2;
  pg.H = paper ? 780 * h : 750 * h;
  const double line = 1.3 * pg.font / (pg.H * 72 / pg.dpi);
  pg.top = paper ? 1 - (double((n_runs + most + 3) / 4) + 0.4) * line
                 : 1 - 2.2 * line;
  pg.bot = 3.2 * line;
  return pg;
}

/// The plots' data blocks, and per panel (|e|, theta_e, v, w) the clauses
/// drawing them: colour per run, dash type per follower (by position).
struct PlotData {
  std::string blocks;
  std::vector<std::string> clauses[4];
  std::string dash_key;   ///< the key's entries for the dash types
  double threshold = -1;  ///< the largest settle threshold
};

/// The most followers a run has curves of.
std::size_t mostFollowers(const std::vector<RunData>& runs) {
  std::size_t most = 0;
  for (const auto& r : runs) most = std::max(most, r.order.size());
  return most;
}

/// Sets pg's time range to the curves', and returns the smallest positive
/// |e| (the log axis's floor, at least 1e-6).
double timeRange(const std::vector<RunData>& runs, Page& pg) {
  double t0 = 1e300, t1 = -1e300, floor = 1e300;
  for (const auto& r : runs)
    for (const auto& [n, c] : r.curves) {
      if (c.t.empty()) continue;
      t0 = std::min(t0, c.t.front());
      t1 = std::max(t1, c.t.back());
      for (double e : c.e)
        if (e > 0) floor = std::min(floor, e);
    }
  if (!(t1 > t0)) t0 = 0, t1 = 1;
  pg.t0 = t0, pg.t1 = t1;
  return floor < 1e300 ? std::max(floor, 1e-6) : 1e-6;
}

/// Curve `q` of `c` (0 |e|, 1 theta_e, 2 v, 3 w) as a data block named
/// `name`, decimated to `cols` pixel columns (|e| kept above `floor`).
std::string curveBlock(const std::string& name, const Curve& c, int q,
                       const Page& pg, std::size_t cols, double floor) {
  const std::vector<double>* ys[4] = {&c.e, &c.th, &c.v, &c.w};
  const std::vector<double>& y = *ys[q];
  std::string b = name + " << EOD\n";
  char buf[64];
  for (std::size_t k : decimateMinMax(c.t, y, pg.t0, pg.t1, cols)) {
    std::snprintf(buf, sizeof buf, "%.4f %.7g\n", c.t[k],
                  q == 0 ? std::max(y[k], floor) : y[k]);
    b += buf;
  }
  return b + "EOD\n";
}

PlotData plotData(const std::vector<RunData>& runs, const Page& pg,
                  double floor) {
  PlotData d;
  const auto cols = static_cast<std::size_t>((pg.rr - pg.l) * pg.W);
  for (std::size_t ri = 0; ri < runs.size(); ++ri) {
    const auto& r = runs[ri];
    const std::string colour = detail::robotColourHex(ri + 1);
    for (std::size_t fi = 0; fi < r.order.size(); ++fi)
      for (int q = 0; q < 4; ++q) {
        const std::string name = "$c" + std::to_string(ri) + "_" +
                                 std::to_string(fi) + "_" + std::to_string(q);
        d.blocks +=
            curveBlock(name, r.curves.at(r.order[fi]), q, pg, cols, floor);
        d.clauses[q].push_back(
            name + " using 1:2 with lines lc rgb '" + colour + "' dt " +
            std::to_string(kDashTypes[fi % 5]) + " " +
            (fi == 0 ? "title " + gnuplotLabel(r.label) : "notitle"));
      }
  }
  for (std::size_t fi = 0; fi < mostFollowers(runs); ++fi) {
    std::string fname = "follower " + std::to_string(fi + 1);
    for (const auto& r : runs)
      if (fi < r.order.size()) {
        fname = r.order[fi];
        break;
      }
    d.dash_key += ", keyentry with lines lc rgb '#000000' dt " +
                  std::to_string(kDashTypes[fi % 5]) + " title " +
                  gnuplotLabel(fname);
  }
  for (const auto& r : runs)
    for (const auto& f : r.followers)
      d.threshold = std::max(d.threshold, f.settle_threshold_m);
  return d;
}

/// A figure's two panels: curves qa over curves qb (0 |e|, 1 theta_e,
/// 2 v, 3 w), with y labels la, lb and symmetric limits lim_a, lim_b
/// drawn where > 0.
struct Panels {
  int qa, qb;
  const char* la;
  const char* lb;
  double lim_a, lim_b;
};

/// The plot commands of one panel (p = 0 the upper, 1 the lower).
std::string panelScript(const Page& pg, const PlotData& d, const Panels& f,
                        int p) {
  std::ostringstream b;
  const int q = p == 0 ? f.qa : f.qb;
  const double ph = (pg.top - pg.bot) / 2;
  const double pt = pg.top - p * ph, pb = pt - ph + 0.012;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "set lmargin at screen %.4f\nset rmargin at screen "
                "%.4f\nset bmargin at screen %.4f\nset tmargin at screen "
                "%.4f\n",
                pg.l, pg.rr, pb, pt);
  b << buf;
  if (p == 1) b << "unset key\nunset title\n";
  b << "set ylabel '" << (p == 0 ? f.la : f.lb) << "'\n"
    << (p == 1 ? "set format x '%g'\nset xlabel 't [s]'\n"
               : "set format x ''\nset xlabel ''\n");
  if (q == 0)
    b << "set logscale y\nset format y '10^{%L}'\n";
  else
    b << "unset logscale y\nset format y '%g'\n";
  b << "plot ";
  for (std::size_t k = 0; k < d.clauses[q].size(); ++k)
    b << (k ? ", \\\n     " : "") << d.clauses[q][k];
  if (p == 0) b << d.dash_key;
  const double lim = p == 0 ? f.lim_a : f.lim_b;
  if (q == 0 && d.threshold > 0)
    b << ", " << d.threshold
      << " with lines lc rgb '#404040' dt 3 lw 1.5 title 'settle "
         "threshold'";
  if (lim > 0)
    b << ", " << lim << " with lines lc rgb '#707070' dt 3 title 'Burger "
      << "limit', " << -lim << " with lines lc rgb '#707070' dt 3 notitle";
  b << "\n";
  return b.str();
}

/// The multiplot of a figure (its key, title and two panels).
std::string multiplotScript(const Page& pg, const PlotData& d,
                            const Panels& f) {
  std::ostringstream b;
  b << "reset\nset grid\nset multiplot\nset xrange [" << pg.t0 << ":" << pg.t1
    << "]\n";
  if (pg.paper)
    b << "set key at screen 0.5,0.995 center top horizontal maxcols 4 "
         "samplen 1.5 width -1 spacing 0.9\n";
  else
    b << "set key at screen " << pg.rr + 0.01 << "," << pg.top
      << " left top box opaque\nset title 'Comparison'\n";
  for (int p = 0; p < 2; ++p) b << panelScript(pg, d, f, p);
  b << "unset multiplot\n";
  return b.str();
}

/// The terminal line of format `ext` (png, pdf or svg).
std::string terminalLine(const Page& pg, const std::string& ext) {
  char buf[256];
  if (ext == "png")
    std::snprintf(buf, sizeof buf,
                  "set terminal pngcairo size %.0f,%.0f enhanced font "
                  "'Sans,%g' fontscale %.6g linewidth %.6g\n",
                  pg.W, pg.H, pg.font, pg.dpi / 96, pg.lw * pg.dpi / 96);
  else if (ext == "pdf")
    std::snprintf(buf, sizeof buf,
                  "set terminal pdfcairo size %.4gin,%.4gin enhanced font "
                  "'Sans,%g' linewidth %.6g\n",
                  pg.W / pg.dpi, pg.H / pg.dpi, pg.font, pg.lw);
  else
    std::snprintf(buf, sizeof buf,
                  "set terminal svg size %.0f,%.0f fixed enhanced font "
                  "'Sans,%g' linewidth %.6g background '#ffffff'\n",
                  pg.W * 72 / pg.dpi, pg.H * 72 / pg.dpi, pg.font, pg.lw);
  return buf;
}

/// compare.gp: the curves inlined, compare_errors and compare_velocity as
/// png, pdf and svg.
std::string compareScript(const std::vector<RunData>& runs, bool paper) {
  Page pg = pageOf(paper, runs.size(), mostFollowers(runs));
  const double floor = timeRange(runs, pg);
  const PlotData d = plotData(runs, pg, floor);
  std::ostringstream gp;
  gp << "# formsim-compare plots; run: gnuplot compare.gp (in this "
        "directory)\nset encoding utf8\n"
     << d.blocks;
  const auto figure = [&](const std::string& name, const Panels& f) {
    const std::string body = multiplotScript(pg, d, f);
    for (const char* ext : {"png", "pdf", "svg"})
      gp << terminalLine(pg, ext) << "set output '" << name << "." << ext
         << "'\n"
         << body << "unset output\n";
  };
  figure("compare_errors", {0, 1, "|e| [m]", "θ_e [rad]", 0, 0});
  figure("compare_velocity",
         {2, 3, "v commanded [m/s]", "ω commanded [rad/s]", 0.22, 2.84});
  return gp.str();
}

void checkOptions(const CompareOptions& opt) {
  if (opt.runs.empty())
    throw InputError("formsim-compare", "", "", "no OUTDIR",
                     "one or more formsim output directories");
  if (opt.out_dir.empty())
    throw InputError("--out", "", "", "missing", "an output directory");
  if (!opt.labels.empty() && opt.labels.size() != opt.runs.size())
    throw InputError(
        "--label", "", "", std::to_string(opt.labels.size()) + " labels",
        "one --label per OUTDIR (" + std::to_string(opt.runs.size()) + ")");
  if (opt.preset != "screen" && opt.preset != "paper")
    throw InputError("--preset", "", "", opt.preset, "screen or paper");
}

/// Every run read and labelled; repeated labels get "#2", "#3".
std::vector<RunData> readRuns(const CompareOptions& opt) {
  std::vector<RunData> runs;
  for (std::size_t i = 0; i < opt.runs.size(); ++i) {
    if (inside(opt.out_dir, opt.runs[i]))
      throw InputError("--out", "", "", opt.out_dir,
                       "a directory outside every OUTDIR (it is inside " +
                           opt.runs[i] + ")");
    runs.push_back(readRun(opt.runs[i]));
    runs.back().label =
        opt.labels.empty() ? runs.back().scenario : opt.labels[i];
  }
  std::map<std::string, int> seen;
  for (auto& r : runs)
    if (++seen[r.label] > 1) r.label += " #" + std::to_string(seen[r.label]);
  return runs;
}

}  // namespace

bool compareRuns(const CompareOptions& opt) {
  checkOptions(opt);
  const std::vector<RunData> runs = readRuns(opt);
  {
    std::error_code ec;
    fs::create_directories(opt.out_dir, ec);
    if (ec) throw OutputError(opt.out_dir, ec.message());
  }
  const fs::path out(opt.out_dir);
  std::vector<Row> rows;
  for (const auto& r : runs)
    for (std::size_t i = 0; i < r.followers.size(); ++i)
      rows.push_back(followerRow(r, i));
  writeFileAtomic((out / "comparison.md").string(), mdTable(rows));
  writeFileAtomic((out / "comparison.csv").string(), csvTable(rows));
  writeFileAtomic((out / "compare.gp").string(),
                  compareScript(runs, opt.preset == "paper"));
  const ProcessResult rc = runProcess({"gnuplot", "compare.gp"}, out.string());
  if (!rc.ok()) {
    std::cerr << "formsim-compare: warning: gnuplot " << rc.describe()
              << "; plots not made\n"
              << rc.output;
    return false;
  }
  for (const char* base : {"compare_errors.pdf", "compare_velocity.pdf"})
    detail::fixPdfDate((out / base).string());
  return true;
}

}  // namespace formsim::io
