#include "formsim/io/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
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

struct RunData {
  std::string dir, label, scenario;
  nlohmann::json summary;
  std::vector<sim::FollowerResult> followers;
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

RunData readRun(const std::string& dir) {
  RunData r;
  r.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, "", "", dir, "a formsim output directory");
  const fs::path sp = fs::path(dir) / "summary.json";
  const fs::path mp = fs::path(dir) / "metrics.csv";
  if (!fs::is_regular_file(sp, ec))
    throw InputError(dir, "", "", "no summary.json",
                     "a formsim output directory (summary.json and "
                     "metrics.csv from a finished run)");
  if (!fs::is_regular_file(mp, ec))
    throw InputError(dir, "", "", "no metrics.csv",
                     "a formsim output directory with [output] metrics_csv "
                     "= true");
  try {
    std::ifstream f(sp);
    r.summary = nlohmann::json::parse(f);
    r.scenario = r.summary.at("scenario").get<std::string>();
    for (const auto& fj : r.summary.at("followers"))
      r.followers.push_back(followerFromJson(fj));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(sp.string(), "", "", e.what(),
                     "formsim's summary.json (scenario, followers)");
  }
  std::ifstream f(mp);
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

}  // namespace

bool compareRuns(const CompareOptions& opt) {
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
  // Labels tell the runs apart: repeated ones get "#2", "#3".
  std::map<std::string, int> seen;
  for (auto& r : runs)
    if (++seen[r.label] > 1) r.label += " #" + std::to_string(seen[r.label]);
  {
    std::error_code ec;
    fs::create_directories(opt.out_dir, ec);
    if (ec) throw OutputError(opt.out_dir, ec.message());
  }
  const fs::path out(opt.out_dir);

  // The tables.
  std::string md =
      "| run | scenario | follower | controller | estimator | settle [s] | "
      "RMS [m] | steady RMS [m] | max [m] | final [m] | RMS heading [rad] | "
      "min clearance [m] | collisions |\n"
      "|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::string csv =
      "run,scenario,dir,follower,controller,estimator,settle_threshold_m,"
      "settle_time_s,rms_error_m,steady_rms_error_m,max_error_m,"
      "final_error_m,rms_heading_error_rad,min_clearance_m,collisions\n";
  const auto csvText = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  const auto mdText = [](const std::string& s) {
    std::string q;
    for (char c : s) q += c == '|' ? std::string("\\|") : std::string(1, c);
    return q;
  };
  for (const auto& r : runs)
    for (const auto& f : r.followers) {
      const std::string settle =
          f.settle_time_s ? num(*f.settle_time_s, "%.2f") : "";
      md += "| " + mdText(r.label) + " | " + mdText(r.scenario) + " | " +
            f.name + " | " + f.controller + " | " + f.estimator + " | " +
            (settle.empty() ? "never" : settle) + " | " +
            num(f.rms_error_m, "%.4f") + " | " +
            num(f.steady_rms_error_m, "%.4f") + " | " +
            num(f.max_error_m, "%.4f") + " | " + num(f.final_error_m, "%.4f") +
            " | " + num(f.rms_heading_error_rad, "%.4f") + " | " +
            num(f.min_clearance_m, "%.3f") + " | " +
            std::to_string(f.collisions) + " |\n";
      csv += csvText(r.label) + "," + csvText(r.scenario) + "," +
             csvText(r.dir) + "," + f.name + "," + f.controller + "," +
             f.estimator + "," + num(f.settle_threshold_m) + "," + settle +
             "," + num(f.rms_error_m) + "," + num(f.steady_rms_error_m) + "," +
             num(f.max_error_m) + "," + num(f.final_error_m) + "," +
             num(f.rms_heading_error_rad) + "," + num(f.min_clearance_m) + "," +
             std::to_string(f.collisions) + "\n";
    }
  writeFileAtomic((out / "comparison.md").string(), md);
  writeFileAtomic((out / "comparison.csv").string(), csv);

  // The plots: colour per run, dash type per follower (by position).
  const bool paper = opt.preset == "paper";
  const double W = paper ? 1050 : 1000, dpi = paper ? 300 : 96,
               font = paper ? 8 : 12, lw = paper ? 1.0 : 1.5;
  const double l = paper ? 0.17 : 0.11, rr = paper ? 0.94 : 0.76;
  const auto cols = static_cast<std::size_t>((rr - l) * W);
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
  floor = floor < 1e300 ? std::max(floor, 1e-6) : 1e-6;
  std::ostringstream gp;
  gp << "# formsim-compare plots; run: gnuplot compare.gp (in this "
        "directory)\nset encoding utf8\n";
  char buf[512];
  std::vector<std::string> curves[4];  // plot clauses per panel
  static const int kDt[] = {1, 2, 4, 5, 3};
  std::size_t most = 0;
  for (std::size_t ri = 0; ri < runs.size(); ++ri) {
    const auto& r = runs[ri];
    most = std::max(most, r.order.size());
    const char* colour = detail::robotColourHex(ri + 1);
    for (std::size_t fi = 0; fi < r.order.size(); ++fi) {
      const Curve& c = r.curves.at(r.order[fi]);
      const std::vector<double>* ys[4] = {&c.e, &c.th, &c.v, &c.w};
      for (int q = 0; q < 4; ++q) {
        const std::string name = "$c" + std::to_string(ri) + "_" +
                                 std::to_string(fi) + "_" + std::to_string(q);
        gp << name << " << EOD\n";
        for (std::size_t k : decimateMinMax(c.t, *ys[q], t0, t1, cols)) {
          const double y = q == 0 ? std::max((*ys[q])[k], floor) : (*ys[q])[k];
          std::snprintf(buf, sizeof buf, "%.4f %.7g\n", c.t[k], y);
          gp << buf;
        }
        gp << "EOD\n";
        std::snprintf(
            buf, sizeof buf, "%s using 1:2 with lines lc rgb '%s' dt %d %s",
            name.c_str(), colour, kDt[fi % 5],
            fi == 0 ? ("title " + gnuplotLabel(r.label)).c_str() : "notitle");
        curves[q].push_back(buf);
      }
    }
  }
  // Dash type per follower position, in the key.
  std::string dash_key;
  for (std::size_t fi = 0; fi < most; ++fi) {
    std::string fname = "follower " + std::to_string(fi + 1);
    for (const auto& r : runs)
      if (fi < r.order.size()) {
        fname = r.order[fi];
        break;
      }
    std::snprintf(buf, sizeof buf,
                  ", keyentry with lines lc rgb '#000000' dt %d title %s",
                  kDt[fi % 5], gnuplotQuote(fname).c_str());
    dash_key += buf;
  }
  double thr = -1;
  for (const auto& r : runs)
    for (const auto& f : r.followers) thr = std::max(thr, f.settle_threshold_m);
  const double h = paper ? 1.6 : 1.2;
  const double H = paper ? 780 * h : 750 * h;
  const double line = 1.3 * font / (H * 72 / dpi);
  const double top =
      paper ? 1 - (double((runs.size() + most + 3) / 4) + 0.4) * line
            : 1 - 2.2 * line;
  const double bot = 3.2 * line;
  const auto figure = [&](const std::string& name, int qa, int qb,
                          const char* la, const char* lb, double lim_a,
                          double lim_b) {
    std::ostringstream b;
    b << "reset\nset grid\nset multiplot\nset xrange [" << t0 << ":" << t1
      << "]\n";
    if (paper)
      b << "set key at screen 0.5,0.995 center top horizontal maxcols 4 "
           "samplen 1.5 width -1 spacing 0.9\n";
    else
      b << "set key at screen " << rr + 0.01 << "," << top
        << " left top box opaque\nset title 'Comparison'\n";
    const double ph = (top - bot) / 2;
    for (int p = 0; p < 2; ++p) {
      const int q = p == 0 ? qa : qb;
      const double pt = top - p * ph, pb = pt - ph + 0.012;
      std::snprintf(buf, sizeof buf,
                    "set lmargin at screen %.4f\nset rmargin at screen "
                    "%.4f\nset bmargin at screen %.4f\nset tmargin at screen "
                    "%.4f\n",
                    l, rr, pb, pt);
      b << buf;
      if (p == 1) b << "unset key\nunset title\n";
      b << "set ylabel '" << (p == 0 ? la : lb) << "'\n"
        << (p == 1 ? "set format x '%g'\nset xlabel 't [s]'\n"
                   : "set format x ''\nset xlabel ''\n");
      if (q == 0)
        b << "set logscale y\nset format y '10^{%L}'\n";
      else
        b << "unset logscale y\nset format y '%g'\n";
      b << "plot ";
      for (std::size_t k = 0; k < curves[q].size(); ++k)
        b << (k ? ", \\\n     " : "") << curves[q][k];
      if (p == 0) b << dash_key;
      const double lim = p == 0 ? lim_a : lim_b;
      if (q == 0 && thr > 0)
        b << ", " << thr
          << " with lines lc rgb '#404040' dt 3 lw 1.5 title 'settle "
             "threshold'";
      if (lim > 0)
        b << ", " << lim << " with lines lc rgb '#707070' dt 3 title 'Burger "
          << "limit', " << -lim << " with lines lc rgb '#707070' dt 3 notitle";
      b << "\n";
    }
    b << "unset multiplot\n";
    for (const char* ext : {"png", "pdf", "svg"}) {
      const std::string e = ext;
      if (e == "png")
        std::snprintf(buf, sizeof buf,
                      "set terminal pngcairo size %.0f,%.0f enhanced font "
                      "'Sans,%g' fontscale %.6g linewidth %.6g\n",
                      W, H, font, dpi / 96, lw * dpi / 96);
      else if (e == "pdf")
        std::snprintf(buf, sizeof buf,
                      "set terminal pdfcairo size %.4gin,%.4gin enhanced font "
                      "'Sans,%g' linewidth %.6g\n",
                      W / dpi, H / dpi, font, lw);
      else
        std::snprintf(buf, sizeof buf,
                      "set terminal svg size %.0f,%.0f fixed enhanced font "
                      "'Sans,%g' linewidth %.6g background '#ffffff'\n",
                      W * 72 / dpi, H * 72 / dpi, font, lw);
      gp << buf << "set output '" << name << "." << e << "'\n"
         << b.str() << "unset output\n";
    }
  };
  figure("compare_errors", 0, 1, "|e| [m]", "θ_e [rad]", 0, 0);
  figure("compare_velocity", 2, 3, "v commanded [m/s]", "ω commanded [rad/s]",
         0.22, 2.84);
  writeFileAtomic((out / "compare.gp").string(), gp.str());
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
