#include "formsim/sweep/report.h"

#include "formsim/core/files.h"

#include "formsim/core/process.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "formsim/config/ini.h"

namespace fs = std::filesystem;

namespace formsim::sweep {

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return config::formatReal(v);
}
std::string num(const std::optional<double>& v) {
  return v ? num(*v) : std::string();
}

/// RFC 4180: quote a field holding a comma, a quote or a line break.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

/// The run's figure is 0 or 1: reported as a proportion with its Wilson
/// interval.
bool isProportion(const std::string& m) { return m == "collision_free"; }

Proportion proportionOf(const CellStat& s) {
  const auto k = static_cast<std::size_t>(
      std::llround(s.ci.mean * static_cast<double>(s.ci.n)));
  return wilsonInterval(k, s.ci.n);
}

const char* metricLabel(const std::string& m) {
  if (m == "rms_error_m") return "RMS formation error [m]";
  if (m == "steady_rms_error_m") return "steady RMS error [m]";
  if (m == "max_error_m") return "max error [m]";
  if (m == "final_error_m") return "final error [m]";
  if (m == "settle_time_s") return "settle time [s]";
  if (m == "min_clearance_m") return "min clearance [m]";
  if (m == "collision_free") return "collision-free runs [fraction]";
  if (m == "stuck_time_s") return "longest time stuck [s]";
  if (m == "deadlocks") return "deadlocks";
  return "collisions";
}

std::string fmtG(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// "mean ± half" with the count of defined runs when some are missing.
std::string fmtStat(const CellStat& s) {
  const bool settle = s.metric == "settle_time_s";
  std::string t;
  if (isProportion(s.metric)) {
    if (s.ci.n == 0) return "–";
    const Proportion w = proportionOf(s);
    return std::to_string(w.k) + "/" + std::to_string(w.n) + " = " +
           fmtG(100.0 * w.p, 4) + " % [" + fmtG(100.0 * w.lo, 3) + ", " +
           fmtG(100.0 * w.hi, 4) + "] %";
  }
  if (s.ci.n == 0) return settle ? "never" : "–";
  if (s.ci.n == 1)
    t = fmtG(s.ci.mean, 4) + " (n = 1)";
  else
    t = fmtG(s.ci.mean, 4) + " ± " + fmtG(s.ci.half, 2);
  if (s.ci.n < s.runs)
    t += " (" + std::to_string(s.ci.n) + "/" + std::to_string(s.runs) +
         (settle ? " settled)" : ")");
  return t;
}

const auto gpQuote = gnuplotQuote;

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                          "#9467bd", "#8c564b", "#e377c2", "#17becf"};

}  // namespace

std::optional<double> formationMetric(const RunRecord& r,
                                      const std::string& m) {
  const auto& fs = r.followers;
  if (m == "collisions") return static_cast<double>(r.collisions);
  if (m == "collision_free") return r.collisions == 0 ? 1.0 : 0.0;
  if (fs.empty()) return std::nullopt;
  if (m == "stuck_time_s") {
    double mx = 0.0;
    for (const auto& f : fs) mx = std::max(mx, f.stuck_time_s);
    return mx;
  }
  if (m == "deadlocks") {
    double n = 0.0;
    for (const auto& f : fs) n += static_cast<double>(f.deadlocks);
    return n;
  }
  if (m == "rms_error_m" || m == "steady_rms_error_m") {
    double sum2 = 0.0;
    for (const auto& f : fs) {
      const double v =
          m == "rms_error_m" ? f.rms_error_m : f.steady_rms_error_m;
      if (m == "steady_rms_error_m" && !f.settle_time_s) return std::nullopt;
      sum2 += v * v;
    }
    return std::sqrt(sum2 / double(fs.size()));
  }
  if (m == "max_error_m" || m == "final_error_m") {
    double mx = -std::numeric_limits<double>::infinity();
    for (const auto& f : fs) {
      const double v = m == "max_error_m" ? f.max_error_m : f.final_error_m;
      mx = std::isnan(v) ? v : std::max(mx, v);
      if (std::isnan(mx)) break;
    }
    return mx;
  }
  if (m == "settle_time_s") {
    double mx = 0.0;
    for (const auto& f : fs) {
      if (!f.settle_time_s) return std::nullopt;
      mx = std::max(mx, *f.settle_time_s);
    }
    return mx;
  }
  if (m == "min_clearance_m") {
    double mn = std::numeric_limits<double>::infinity();
    for (const auto& f : fs) mn = std::min(mn, f.min_clearance_m);
    if (std::isinf(mn)) return std::nullopt;
    return mn;
  }
  return std::nullopt;
}

std::string resultsCsv(const Study& st, const std::vector<RunRecord>& recs) {
  static const char* kFormation[] = {"rms_error_m",     "steady_rms_error_m",
                                     "max_error_m",     "final_error_m",
                                     "settle_time_s",   "settled",
                                     "min_clearance_m", "collisions"};
  std::vector<std::string> names;  // followers, in order of first appearance
  for (const auto& r : recs)
    for (const auto& f : r.followers)
      if (std::find(names.begin(), names.end(), f.name) == names.end())
        names.push_back(f.name);
  std::vector<std::string> head{"run", "id"};
  for (const auto& a : st.grid) head.push_back(a.key);
  head.push_back("seed");
  for (const char* c : kFormation) head.push_back(c);
  static const char* kPer[] = {"settle_time_s",      "rms_error_m",
                               "steady_rms_error_m", "max_error_m",
                               "final_error_m",      "min_clearance_m"};
  for (const auto& n : names)
    for (const char* c : kPer) head.push_back(n + "." + c);
  std::string out;
  for (std::size_t i = 0; i < head.size(); ++i)
    out += (i ? "," : "") + csvField(head[i]);
  out += "\n";
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const RunRecord& r = recs[i];
    const Run& run = st.runs[i];
    std::vector<std::string> row{std::to_string(run.index), run.id};
    for (std::size_t a = 0; a < st.grid.size(); ++a)
      row.push_back(st.grid[a].values[st.cells[run.cell].level[a]]);
    row.push_back(std::to_string(run.seed));
    for (const char* c : kFormation) {
      if (std::string(c) == "settled")
        row.push_back(formationMetric(r, "settle_time_s") ? "1" : "0");
      else if (std::string(c) == "collisions")
        row.push_back(std::to_string(r.collisions));
      else
        row.push_back(num(formationMetric(r, c)));
    }
    for (const auto& n : names) {
      const auto it =
          std::find_if(r.followers.begin(), r.followers.end(),
                       [&](const FollowerFigures& f) { return f.name == n; });
      if (it == r.followers.end()) {
        for (std::size_t k = 0; k < std::size(kPer); ++k) row.emplace_back();
        continue;
      }
      const FollowerFigures& f = *it;
      row.push_back(num(f.settle_time_s));
      row.push_back(num(f.rms_error_m));
      row.push_back(f.settle_time_s ? num(f.steady_rms_error_m) : "");
      row.push_back(num(f.max_error_m));
      row.push_back(num(f.final_error_m));
      row.push_back(std::isinf(f.min_clearance_m) ? ""
                                                  : num(f.min_clearance_m));
    }
    for (std::size_t k = 0; k < row.size(); ++k)
      out += (k ? "," : "") + csvField(row[k]);
    out += "\n";
  }
  return out;
}

std::vector<CellStat> cellStats(const Study& st,
                                const std::vector<RunRecord>& recs) {
  std::vector<CellStat> out;
  for (std::size_t c = 0; c < st.cells.size(); ++c)
    for (const auto& m : st.report.metrics) {
      CellStat s;
      s.cell = c;
      s.metric = m;
      std::vector<double> xs;
      for (std::size_t i = 0; i < recs.size(); ++i) {
        if (st.runs[i].cell != c) continue;
        ++s.runs;
        if (const auto v = formationMetric(recs[i], m)) xs.push_back(*v);
      }
      s.ci = meanCI(xs);
      out.push_back(s);
    }
  return out;
}

void writeFileAtomic(const std::string& path, const std::string& text) {
  // A temporary of this process's own: another process (an MPI rank) may
  // write the same file.
  formsim::writeFileAtomic(path, text, ".part." + std::to_string(::getpid()));
}

namespace {

/// How the report lays the cells out: one panel per combination of the
/// grid keys other than x and line, and the cell at (panel, x level, line
/// level).
struct Layout {
  std::vector<std::size_t> other;  ///< the grid keys other than x and line
  std::vector<std::vector<std::size_t>> panel_levels;
  std::map<std::vector<std::size_t>, std::size_t> cell_at;
  std::size_t n_x = 1, n_lines = 1;
};

Layout layoutOf(const Study& st) {
  Layout lo;
  for (std::size_t a = 0; a < st.grid.size(); ++a)
    if (a != st.x_axis && a != st.line_axis) lo.other.push_back(a);
  if (st.line_axis != Study::npos)
    lo.n_lines = st.grid[st.line_axis].values.size();
  if (st.x_axis != Study::npos) lo.n_x = st.grid[st.x_axis].values.size();
  for (std::size_t c = 0; c < st.cells.size(); ++c) {
    std::vector<std::size_t> lv;
    for (const auto a : lo.other) lv.push_back(st.cells[c].level[a]);
    auto it = std::find(lo.panel_levels.begin(), lo.panel_levels.end(), lv);
    const auto panel = static_cast<std::size_t>(it - lo.panel_levels.begin());
    if (it == lo.panel_levels.end()) lo.panel_levels.push_back(lv);
    lo.cell_at[{
        panel, st.x_axis == Study::npos ? 0 : st.cells[c].level[st.x_axis],
        st.line_axis == Study::npos ? 0 : st.cells[c].level[st.line_axis]}] = c;
  }
  return lo;
}

std::string panelTitle(const Study& st, const Layout& lo, std::size_t p) {
  std::vector<std::string> parts;
  for (std::size_t k = 0; k < lo.other.size(); ++k)
    parts.push_back(st.grid[lo.other[k]].key + " = " +
                    st.grid[lo.other[k]].values[lo.panel_levels[p][k]]);
  return join(parts, ", ");
}

std::string pngName(const Study& st, const Layout& lo, std::size_t m,
                    std::size_t p) {
  return st.report.metrics[m] +
         (lo.panel_levels.size() > 1 ? "_" + std::to_string(p + 1) : "") +
         ".png";
}

/// The grid value of `axis` in `cell`.
const std::string& gridValue(const Study& st, std::size_t cell,
                             std::size_t axis) {
  return st.grid[axis].values[st.cells[cell].level[axis]];
}

/// report.csv: the statistics, machine-readable.
std::string reportCsvText(const Study& st, const std::vector<CellStat>& stats) {
  std::vector<std::string> head{"cell"};
  for (const auto& a : st.grid) head.push_back(a.key);
  for (const char* h :
       {"metric", "runs", "n", "mean", "sd", "ci95_half", "ci95_lo", "ci95_hi"})
    head.push_back(h);
  std::string csv;
  for (std::size_t i = 0; i < head.size(); ++i)
    csv += (i ? "," : "") + csvField(head[i]);
  csv += "\n";
  for (const auto& s : stats) {
    std::vector<std::string> row{std::to_string(s.cell)};
    for (std::size_t a = 0; a < st.grid.size(); ++a)
      row.push_back(gridValue(st, s.cell, a));
    row.push_back(s.metric);
    row.push_back(std::to_string(s.runs));
    row.push_back(std::to_string(s.ci.n));
    row.push_back(s.ci.n ? num(s.ci.mean) : "");
    row.push_back(s.ci.n > 1 ? num(s.ci.sd) : "");
    row.push_back(s.ci.n > 1 ? num(s.ci.half) : "");
    // The interval itself: mean -+ half, or Wilson's for a proportion.
    if (isProportion(s.metric) && s.ci.n > 0) {
      const Proportion w = proportionOf(s);
      row.push_back(num(w.lo));
      row.push_back(num(w.hi));
    } else {
      row.push_back(s.ci.n > 1 ? num(s.ci.mean - s.ci.half) : "");
      row.push_back(s.ci.n > 1 ? num(s.ci.mean + s.ci.half) : "");
    }
    for (std::size_t k = 0; k < row.size(); ++k)
      csv += (k ? "," : "") + csvField(row[k]);
    csv += "\n";
  }
  return csv;
}

/// report.md's head: the study, and how its entries are made.
void mdHeader(std::ostream& md, const Study& st) {
  md << "# Study `" << st.study.name << "`\n\n";
  md << "Study `" << st.source << "` on base scenario `" << st.base_path
     << "`: " << st.cells.size() << " cell" << (st.cells.size() == 1 ? "" : "s")
     << " × " << st.seeds.size() << " seed" << (st.seeds.size() == 1 ? "" : "s")
     << " = " << st.runs.size() << " runs.";
  if (!st.fixed.empty()) {
    std::vector<std::string> f;
    for (const auto& kv : st.fixed)
      f.push_back("`" + kv.first + " = " + kv.second + "`");
    md << " Fixed: " << join(f, ", ") << ".";
  }
  md << "\n\nEach entry is the mean ± the half-width of its 95 % confidence "
        "interval (Student t, n − 1 degrees of freedom) over the seeds of a "
        "cell. Formation figures per run: RMS error = RMS over every "
        "follower's samples (sqrt of the mean of the followers' squared RMS "
        "errors); settle time = when the last follower settled, averaged "
        "over the runs where every follower settled, their count shown as "
        "(k/n settled) when some did not (\"never\": none did); max and final "
        "error = the worst follower's.\n";
}

/// report.md's table of every cell.
void mdCells(std::ostream& md, const Study& st,
             const std::vector<CellStat>& stats) {
  const std::size_t nm = st.report.metrics.size();
  md << "\n## Every cell\n\n|";
  for (const auto& a : st.grid) md << " " << a.key << " |";
  md << " runs |";
  for (const auto& m : st.report.metrics) md << " " << metricLabel(m) << " |";
  md << "\n|";
  for (std::size_t i = 0; i < st.grid.size() + 1 + nm; ++i) md << "---|";
  md << "\n";
  for (std::size_t c = 0; c < st.cells.size(); ++c) {
    md << "|";
    for (std::size_t a = 0; a < st.grid.size(); ++a)
      md << " " << gridValue(st, c, a) << " |";
    md << " " << stats[c * nm].runs << " |";
    for (std::size_t m = 0; m < nm; ++m)
      md << " " << fmtStat(stats[c * nm + m]) << " |";
    md << "\n";
  }
}

/// report.md's pivot table of metric `m` in panel `p` (rows: x values,
/// columns: line values).
void mdPivot(std::ostream& md, const Study& st, const Layout& lo,
             const std::vector<CellStat>& stats, std::size_t m, std::size_t p) {
  const std::size_t nm = st.report.metrics.size();
  md << "\n| " << st.grid[st.x_axis].key << " \\ " << st.grid[st.line_axis].key
     << " |";
  for (const auto& v : st.grid[st.line_axis].values) md << " " << v << " |";
  md << "\n|---|";
  for (std::size_t l = 0; l < lo.n_lines; ++l) md << "---|";
  md << "\n";
  for (std::size_t x = 0; x < lo.n_x; ++x) {
    md << "| " << st.grid[st.x_axis].values[x] << " |";
    for (std::size_t l = 0; l < lo.n_lines; ++l) {
      const auto it = lo.cell_at.find({p, x, l});
      md << " "
         << (it == lo.cell_at.end() ? "" : fmtStat(stats[it->second * nm + m]))
         << " |";
    }
    md << "\n";
  }
}

std::string reportMdText(const Study& st, const Layout& lo,
                         const std::vector<CellStat>& stats) {
  std::ostringstream md;
  mdHeader(md, st);
  mdCells(md, st, stats);
  const bool pivot = st.x_axis != Study::npos && st.line_axis != Study::npos;
  for (std::size_t m = 0; m < st.report.metrics.size(); ++m) {
    if (!pivot && !st.report.plots) break;
    md << "\n## " << metricLabel(st.report.metrics[m]) << "\n";
    for (std::size_t p = 0; p < lo.panel_levels.size(); ++p) {
      if (!lo.other.empty()) md << "\n### " << panelTitle(st, lo, p) << "\n";
      if (pivot) mdPivot(md, st, lo, stats, m, p);
      if (st.report.plots && st.x_axis != Study::npos)
        md << "\n![" << metricLabel(st.report.metrics[m]) << "]("
           << pngName(st, lo, m, p) << ")\n";
    }
  }
  return md.str();
}

/// Where the plots put each x value: a numeric axis at the values
/// themselves (sorted); a categorical one (any value not a number) at 0, 1,
/// 2, ... in the grid's order, labelled with the values.
struct XPlacement {
  bool numeric = true;
  std::vector<double> pos;         ///< per x level
  std::vector<std::size_t> order;  ///< the x levels, left to right
};

XPlacement placeX(const Axis& xa) {
  XPlacement xp;
  const std::size_t n = xa.values.size();
  xp.pos.resize(n);
  for (std::size_t x = 0; x < n; ++x)
    xp.numeric = xp.numeric && config::parseReal(xa.values[x], xp.pos[x]);
  if (!xp.numeric)
    for (std::size_t x = 0; x < n; ++x) xp.pos[x] = double(x);
  xp.order.resize(n);
  for (std::size_t x = 0; x < n; ++x) xp.order[x] = x;
  std::stable_sort(
      xp.order.begin(), xp.order.end(),
      [&](std::size_t a, std::size_t b) { return xp.pos[a] < xp.pos[b]; });
  return xp;
}

/// Categorical x: line l's points sit this far from their category's
/// position, so that the error bars of the lines stand side by side.
double dodge(std::size_t l, std::size_t n_lines) {
  const double step = std::min(0.15, 0.6 / double(n_lines));
  return (double(l) - 0.5 * double(n_lines - 1)) * step;
}

/// report.gp's settings common to every plot.
void gpHeader(std::ostream& gp, const Axis& xa, const XPlacement& xp) {
  gp << "# formsim-sweep report plots; run: gnuplot report.gp (in this "
        "directory)\n"
        "set terminal pngcairo size 900,600 enhanced font 'Sans,11' "
        "linewidth 1.5\nset grid\nset key top left inside box opaque "
        "noenhanced\n";
  if (xp.numeric) gp << "set style fill transparent solid 0.2 noborder\n";
  gp << "set xlabel " << gpQuote(xa.key) << " noenhanced\n";
  if (xp.numeric) {
    gp << "set offsets graph 0.03, graph 0.03, 0, 0\n";
    return;
  }
  const std::size_t n = xa.values.size();
  gp << "set xrange [-0.5:" << n - 0.5 << "]\nset xtics (";
  for (std::size_t x = 0; x < n; ++x)
    gp << (x ? ", " : "") << gpQuote(xa.values[x]) << " " << x;
  gp << ") noenhanced\n";
}

/// The data block `name` of line `l` of metric `m` in panel `p`: per x
/// level (left to right) "x mean lo hi", lo and hi the 95 % CI's ends.
void gpData(std::ostream& gp, const std::string& name, const Layout& lo,
            const XPlacement& xp, const std::vector<CellStat>& stats,
            std::size_t nm, std::size_t m, std::size_t p, std::size_t l) {
  const double shift = xp.numeric ? 0.0 : dodge(l, lo.n_lines);
  gp << name << " << EOD\n";
  for (const auto x : xp.order) {
    const auto it = lo.cell_at.find({p, x, l});
    if (it == lo.cell_at.end()) continue;
    const CellStat& s = stats[it->second * nm + m];
    if (s.ci.n == 0 || !std::isfinite(s.ci.mean)) continue;
    const double h = s.ci.n > 1 && std::isfinite(s.ci.half) ? s.ci.half : 0.0;
    const double at = xp.numeric ? xp.pos[x] : xp.pos[x] + shift;
    gp << num(at) << " " << num(s.ci.mean) << " " << num(s.ci.mean - h) << " "
       << num(s.ci.mean + h) << "\n";
  }
  gp << "EOD\n";
}

/// One line's plot clauses: numeric x, the mean as a line with its CI as a
/// filled band; categorical x, the mean as points with the CI as error
/// bars (no line, no band: there is nothing between two categories).
std::string gpClauses(const std::string& block, const XPlacement& xp,
                      const char* col, const std::string& title) {
  std::ostringstream c;
  if (xp.numeric)
    c << block << " using 1:3:4 with filledcurves lc rgb '" << col
      << "' notitle, " << block
      << " using 1:2 with linespoints lw 2 pt 7 lc rgb '" << col << "' title "
      << gpQuote(title);
  else
    c << block << " using 1:2:3:4 with yerrorbars lw 2 pt 7 ps 1.2 lc rgb '"
      << col << "' title " << gpQuote(title);
  return c.str();
}

/// report.gp: the data inlined, one PNG per metric and panel.
std::string reportGpText(const Study& st, const Layout& lo,
                         const std::vector<CellStat>& stats) {
  const std::size_t nm = st.report.metrics.size();
  const XPlacement xp = placeX(st.grid[st.x_axis]);
  std::ostringstream gp;
  gpHeader(gp, st.grid[st.x_axis], xp);
  for (std::size_t m = 0; m < nm; ++m)
    for (std::size_t p = 0; p < lo.panel_levels.size(); ++p) {
      std::vector<std::string> blocks;
      for (std::size_t l = 0; l < lo.n_lines; ++l) {
        blocks.push_back("$m" + std::to_string(m) + "p" + std::to_string(p) +
                         "l" + std::to_string(l));
        gpData(gp, blocks.back(), lo, xp, stats, nm, m, p, l);
      }
      std::string title = metricLabel(st.report.metrics[m]);
      title += ": mean and 95 % CI over " + std::to_string(st.seeds.size()) +
               " seeds";
      std::string title_gp = gpQuote(title);
      if (!lo.other.empty())
        title_gp += ".\"\\n\"." + gpQuote(panelTitle(st, lo, p));
      gp << "set output " << gpQuote(pngName(st, lo, m, p)) << "\n"
         << "set title " << title_gp << " noenhanced\n"
         << "set ylabel " << gpQuote(metricLabel(st.report.metrics[m]))
         << " noenhanced\nplot ";
      for (std::size_t l = 0; l < lo.n_lines; ++l) {
        const std::string t = st.line_axis == Study::npos
                                  ? std::string("mean")
                                  : st.grid[st.line_axis].key + " = " +
                                        st.grid[st.line_axis].values[l];
        gp << (l ? ", \\\n     " : "")
           << gpClauses(blocks[l], xp, kColours[l % std::size(kColours)], t);
      }
      gp << "\n";
    }
  gp << "unset output\n";
  return gp.str();
}

/// Runs gnuplot on out_dir/report.gp; false (a warning on stderr) if it
/// failed.
bool runGnuplot(const std::string& out_dir) {
  const ProcessResult rc = runProcess({"gnuplot", "report.gp"}, out_dir);
  if (rc.ok()) return true;
  std::cerr << "formsim-sweep: warning: gnuplot " << rc.describe()
            << "; the report's plots are not made";
  if (!rc.started)
    std::cerr << " (install gnuplot-nox, then run gnuplot report.gp in "
              << out_dir << ")";
  std::cerr << "\n";
  if (!rc.output.empty()) std::cerr << rc.output;
  return false;
}

}  // namespace

bool writeReport(const Study& st, const std::vector<RunRecord>& recs,
                 const std::string& out_dir) {
  const auto stats = cellStats(st, recs);
  const Layout lo = layoutOf(st);
  const fs::path out(out_dir);
  writeFileAtomic((out / "report.csv").string(), reportCsvText(st, stats));
  writeFileAtomic((out / "report.md").string(), reportMdText(st, lo, stats));
  if (!st.report.plots || st.x_axis == Study::npos) return true;
  writeFileAtomic((out / "report.gp").string(), reportGpText(st, lo, stats));
  return runGnuplot(out_dir);
}

}  // namespace formsim::sweep
