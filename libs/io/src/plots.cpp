#include "formsim/io/plots.h"

#include <mrpt/img/CImage.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <zlib.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iostream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/process.h"
#include "formsim/figure/axes.h"
#include "formsim/figure/canvas.h"
#include "formsim/figure/gif.h"
#include "formsim/formation/controller.h"
#include "formsim/io/output.h"
#include "formsim/world/world.h"
#include "palette.h"
#include "png_bytes.h"

namespace fs = std::filesystem;

namespace formsim::io {

// -------------------------------------------------------------- [plots] --

void PlotParams::visit(params::Visitor& v) {
  v.choice("preset", preset, {"screen", "paper"},
           "how the figures look: screen ([output] plot_width_px x "
           "plot_height_px) or paper (single column, 3.5 in wide, 8 pt "
           "fonts; PNG at 300 dpi)");
  v.choice("overview_extent", overview_extent, {"run", "map"},
           "overview.png shows the run's bounding box plus overview_margin_m "
           "(run) or the whole map (map)");
  v.real("overview_margin_m", overview_margin_m, "m",
         "margin around the run in overview.png (and formation.gif with "
         "animation_view = run)",
         params::Range::closed(0.0, 1000.0));
  v.flag("animation_scans", animation_scans,
         "draw the leader's laser scan hits in formation.gif");
  v.textList("formats", formats,
             "the files of each plot (trajectories, tracking_errors, "
             "linear_velocity, angular_velocity): any of png pdf svg, drawn "
             "by cairo; overview.png and formation.gif are raster only");
  v.choice("animation_view", animation_view, {"follow", "run"},
           "formation.gif's view: follow (a window around the robots that "
           "moves with them: the largest extent the robots take over the "
           "run plus animation_margin_m each side, at least "
           "animation_window_min_m across) or run (the whole run's box, as "
           "overview.png)");
  v.real("animation_margin_m", animation_margin_m, "m",
         "follow view: the margin around the robots in formation.gif",
         params::Range::closed(0.0, 1000.0));
  v.real("animation_window_min_m", animation_window_min_m, "m",
         "follow view: the smallest width and height of formation.gif's "
         "window",
         params::Range::closed(0.1, 10000.0));
}

const std::vector<std::string>& plotBaseNames() {
  static const std::vector<std::string> n{
      "trajectories", "tracking_errors", "linear_velocity", "angular_velocity"};
  return n;
}

std::string plotFormatsProblem(const PlotParams& p) {
  static const std::vector<std::string> known{"png", "pdf", "svg"};
  if (p.formats.empty()) return "at least one of png pdf svg";
  for (std::size_t i = 0; i < p.formats.size(); ++i) {
    if (std::find(known.begin(), known.end(), p.formats[i]) == known.end())
      return "each of png pdf svg (got '" + p.formats[i] + "')";
    for (std::size_t j = 0; j < i; ++j)
      if (p.formats[j] == p.formats[i])
        return "each of png pdf svg at most once ('" + p.formats[i] +
               "' twice)";
  }
  return {};
}

// ----------------------------------------------------------- decimation --

namespace {
/// Smallest and largest of y[a, b) (b > a; the first of equals, NaN left
/// out), in index order, each once, appended to `out`.
void keepExtremes(const std::vector<double>& y, std::size_t a, std::size_t b,
                  std::vector<std::size_t>& out) {
  std::size_t lo = b, hi = b;
  for (std::size_t k = a; k < b; ++k) {
    if (std::isnan(y[k])) continue;
    if (lo == b || y[k] < y[lo]) lo = k;
    if (hi == b || y[k] > y[hi]) hi = k;
  }
  for (std::size_t p : {std::min(lo, hi), std::max(lo, hi)})
    if (p < b && (out.empty() || out.back() != p)) out.push_back(p);
}
}  // namespace

std::vector<std::size_t> decimateMinMax(const std::vector<double>& t,
                                        const std::vector<double>& y, double t0,
                                        double t1, std::size_t columns) {
  std::vector<std::size_t> out;
  const std::size_t n = std::min(t.size(), y.size());
  if (n == 0) return out;
  if (columns == 0) columns = 1;
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  const auto column = [&](double tk) {
    const double c = std::floor((tk - t0) / span * double(columns));
    if (!(c > 0)) return std::size_t{0};
    return std::min(columns - 1, static_cast<std::size_t>(c));
  };
  std::size_t a = 0;
  while (a < n) {
    const std::size_t c = column(t[a]);
    std::size_t b = a + 1;
    while (b < n && column(t[b]) == c) ++b;
    keepExtremes(y, a, b, out);
    a = b;
  }
  // The curve's own ends, so it spans its whole time range.
  if (out.empty() || out.front() != 0) out.insert(out.begin(), 0);
  if (out.back() != n - 1) out.push_back(n - 1);
  return out;
}

void Envelope::add(double t, double y) {
  // The open bucket keeps its first, smallest, largest (the first of
  // equals, NaN left out) and last sample as they come.
  const Sample s{t, y, open_};
  if (open_ == 0) first_ = s;
  last_ = s;
  if (!std::isnan(y)) {
    if (lo_.at == kNone || y < lo_.y) lo_ = s;
    if (hi_.at == kNone || y > hi_.y) hi_ = s;
  }
  ++open_;
  if (open_ == per_) flush();
}

void Envelope::flush() {
  if (open_ == 0) return;
  Sample pick[4] = {first_, lo_, hi_, last_};
  std::sort(pick, pick + 4,
            [](const Sample& a, const Sample& b) { return a.at < b.at; });
  std::size_t kept = kNone;
  for (const Sample& p : pick)
    if (p.at != kNone && p.at != kept) {
      t_.push_back(p.t);
      y_.push_back(p.y);
      kept = p.at;
    }
  open_ = 0;
  lo_.at = hi_.at = kNone;
}

std::vector<double> Envelope::times() const {
  Envelope e(*this);
  e.flush();
  return e.t_;
}

std::vector<double> Envelope::values() const {
  Envelope e(*this);
  e.flush();
  return e.y_;
}

// ----------------------------------------------------------- PlotRecorder --

PlotRecorder::PlotRecorder(const sim::Scenario& sc,
                           std::vector<std::string> robot_names,
                           std::size_t max_points, bool envelopes, bool scans)
    : names_(std::move(robot_names)),
      series_(names_.size()),
      offset_m_(names_.size(), 0.0),
      laser_(sc.laser),
      envelopes_(envelopes),
      record_scans_(scans) {
  const double ticks = sc.scenario.duration_s * sc.scenario.control_rate_hz;
  stride_ = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ticks / double(max_points))));
  const auto per = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ticks / double(kEnvelopeBuckets))));
  for (auto& s : series_)
    for (Envelope* e : {&s.ev, &s.ew, &s.ex_e, &s.ey_e, &s.eerror, &s.etheta_e,
                        &s.ecmd_v, &s.ecmd_w})
      *e = Envelope(per);
  for (std::size_t f = 0; f < sc.followers.size(); ++f)
    if (f + 1 < offset_m_.size())
      offset_m_[f + 1] = sc.followers[f].slot.offset_m;
}

void PlotRecorder::onTick(const sim::TickView& tick) {
  if (record_scans_ && tick.scans)
    for (const auto& sc : *tick.scans)
      if (sc.robot == 0) {  // the leader's
        std::vector<Point2> b;
        sensors::scanPointsB(sc, laser_, b);
        const Pose2& p = (*tick.poses)[0];
        const double c = std::cos(p.theta), s = std::sin(p.theta);
        last_scan_.clear();
        for (const Point2& q : b)
          last_scan_.push_back(
              {p.x + c * q.x - s * q.y, p.y + s * q.x + c * q.y});
      }
  if (envelopes_) {
    for (std::size_t i = 0; i < series_.size(); ++i) {
      const Twist2& u = (*tick.twists)[i];
      series_[i].ev.add(tick.t_s, u.v);
      series_[i].ew.add(tick.t_s, u.w);
    }
    for (const auto& f : *tick.followers) {
      Series& s = series_[f.robot.index];
      s.ex_e.add(tick.t_s, f.x_e_m);
      s.ey_e.add(tick.t_s, f.y_e_m);
      s.eerror.add(tick.t_s, f.error_m);
      s.etheta_e.add(tick.t_s, f.theta_e_rad);
      s.ecmd_v.add(tick.t_s, f.command.v);
      s.ecmd_w.add(tick.t_s, f.command.w);
    }
  }
  if (k_++ % stride_ != 0) return;
  for (std::size_t i = 0; i < series_.size(); ++i) {
    Series& s = series_[i];
    const Pose2& p = (*tick.poses)[i];
    const Twist2& u = (*tick.twists)[i];
    s.t.push_back(tick.t_s);
    s.x.push_back(p.x);
    s.y.push_back(p.y);
    s.theta.push_back(p.theta);
    s.v.push_back(u.v);
    s.w.push_back(u.w);
  }
  for (const auto& f : *tick.followers) {
    Series& s = series_[f.robot.index];
    s.x_e.push_back(f.x_e_m);
    s.y_e.push_back(f.y_e_m);
    s.error.push_back(f.error_m);
    s.theta_e.push_back(f.theta_e_rad);
    // The slot's point: the control point plus the error (follower frame).
    const Pose2& p = (*tick.poses)[f.robot.index];
    const double c = std::cos(p.theta), sn = std::sin(p.theta);
    const double d = offset_m_[f.robot.index];
    s.slot_x.push_back(p.x + d * c + c * f.x_e_m - sn * f.y_e_m);
    s.slot_y.push_back(p.y + d * sn + sn * f.x_e_m + c * f.y_e_m);
    s.leader = static_cast<long>(f.leader.index);
  }
  if (record_scans_) scans_.push_back(last_scan_);
}

namespace {

/// The plots' temporary directory in `out_dir`, made empty; removed on
/// every way out.
struct Staging {
  fs::path dir;
  /// Syncs the figures written with writeStaged as they come, beside the
  /// threads drawing them: once it is done, renames put them in place.
  std::unique_ptr<FileSyncer> sync = std::make_unique<FileSyncer>();
  explicit Staging(fs::path d) : dir(std::move(d)) {}
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  static Staging make(const fs::path& out_dir) {
    const fs::path d = out_dir / kPlotsStagingDir;
    removeOutput(d.string());
    std::error_code ec;
    fs::create_directory(d, ec);
    if (ec) throw OutputError(d.string(), ec.message());
    return Staging(d);
  }
  ~Staging() {
    sync.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

namespace {

/// The preset's sizes. PNGs are rendered at `dpi` (fonts in points at that
/// resolution: pngcairo draws fonts at 96 dpi, hence fontscale dpi / 96); the
/// PDF and SVG have the same size in inches.
struct Look {
  bool paper = false;
  double w_px = 1000, h_px = 750;  // a figure of height factor 1, at dpi
  double dpi = 96, font_pt = 12, lw = 1.5;
  double l = 0.11, r = 0.80;  // every time plot's area, screen fractions
  int key_cols = 1;           // paper: key above the plot, in columns
  std::size_t columns() const {
    return static_cast<std::size_t>(std::ceil((r - l) * w_px));
  }
  double heightPt(double h) const { return h_px * h * 72.0 / dpi; }
};

/// The preset's look for keys whose longest title has `chars` characters:
/// screen: the plot area ends where the key (right of it) needs room;
/// paper: as many key columns above the plot as fit.
Look lookFor(const OutputParams& out, std::size_t chars) {
  Look k;
  if (out.plot.preset == "paper") {
    k.paper = true;
    k.w_px = 1050;  // 3.5 in at 300 dpi
    k.h_px = 780;   // 2.6 in
    k.dpi = 300;
    k.font_pt = 8;
    k.lw = 1.0;
    k.l = 0.17;
    k.r = 0.94;
    const double entry_pt = (0.62 * double(chars) + 3.5) * k.font_pt;
    k.key_cols = std::max(1, static_cast<int>(0.96 * 252.0 / entry_pt));
  } else {
    k.w_px = double(out.plot_width_px);
    k.h_px = double(out.plot_height_px);
    const double key_px =
        (0.62 * double(chars) + 6.0) * k.font_pt * k.dpi / 72.0;
    k.r = std::clamp(1.0 - key_px / k.w_px, 0.55, 0.85);
  }
  return k;
}

/// Bottom of the plot area (room for the x tic labels and label).
double bottomOf(const Look& k, double h) {
  return (k.paper ? 3.2 : 3.9) * 1.3 * k.font_pt / k.heightPt(h);
}

/// Point types, one per robot (filled, then open shapes).
int pointType(std::size_t i) {
  static const int kPt[] = {7, 5, 9, 11, 13, 15, 4, 6, 8, 10, 12};
  return kPt[i % 11];
}
/// Dash types, one per robot: solid for the leader.
int dashType(std::size_t i) {
  static const int kDt[] = {1, 2, 4, 5, 3};
  return kDt[i % 5];
}

/// The path with points closer than eps to the last kept one dropped (the
/// first and last are kept): what a plot of it at that resolution draws.
std::vector<std::size_t> thinPath(const std::vector<double>& x,
                                  const std::vector<double>& y, double eps) {
  std::vector<std::size_t> keep;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!keep.empty() && k + 1 < x.size() &&
        std::hypot(x[k] - x[keep.back()], y[k] - y[keep.back()]) < eps)
      continue;
    keep.push_back(k);
  }
  return keep;
}

/// The unknown cells of the map a world was built from (P(occupied) = 0.5
/// there: ROS map_server grey, MRPT's unobserved cells), which the world
/// itself does not keep (it is occupied or free). Read again from the
/// world's gridmap or ROS map for the overview, by the rules of
/// libs/world's loaders; best effort: empty if the map cannot be read again
/// (or is an image or empty world), and the overview then draws no grey.
/// A map drawn under a figure: grey pixels, row 0 at the top, and what
/// they show.
struct MapImage {
  std::vector<std::uint8_t> px;
  int w = 0, h = 0;
  bool walls = false, unknown = false;
};

struct UnknownCells {
  double x0 = 0, y0 = 0, res = 1;
  std::size_t w = 0, h = 0;
  std::vector<std::uint8_t> cell;  // row 0 at the bottom
  bool at(double x, double y) const {
    if (cell.empty()) return false;
    const double i = std::floor((x - x0) / res), j = std::floor((y - y0) / res);
    if (i < 0 || j < 0 || i >= double(w) || j >= double(h)) return false;
    return cell[static_cast<std::size_t>(j) * w + static_cast<std::size_t>(i)];
  }
};

std::string readAll(const std::string& path) {
  std::string bytes;
  gzFile f = gzopen(path.c_str(), "rb");  // plain files read as they are
  if (!f) return bytes;
  char buf[65536];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0)
    bytes.append(buf, static_cast<std::size_t>(n));
  gzclose(f);
  return n < 0 ? std::string() : bytes;
}

UnknownCells unknownCells(const std::string& world_ini) {
  UnknownCells u;
  if (world_ini.empty()) return u;
  try {
    auto doc = config::IniDocument::fromFile(world_ini);
    world::WorldParams p;
    config::load(doc, "world", p);
    const fs::path file = fs::path(world_ini).parent_path() / p.file;
    if (p.type == "gridmap") {
      const std::string bytes = readAll(file.string());
      if (bytes.empty()) return u;
      mrpt::io::CMemoryStream ms;
      ms.assignMemoryNotOwn(bytes.data(), bytes.size());
      auto arch = mrpt::serialization::archiveFrom(ms);
      const auto grid =
          std::dynamic_pointer_cast<mrpt::maps::COccupancyGridMap2D>(
              arch.ReadObject());
      if (!grid) return u;
      u.x0 = grid->getXMin();
      u.y0 = grid->getYMin();
      u.res = grid->getResolution();
      u.w = grid->getSizeX();
      u.h = grid->getSizeY();
      u.cell.resize(u.w * u.h);
      for (std::size_t j = 0; j < u.h; ++j)
        for (std::size_t i = 0; i < u.w; ++i)
          u.cell[j * u.w + i] =
              std::abs(grid->getCell(int(i), int(j)) - 0.5f) < 0.01f;
    } else if (p.type == "ros_yaml") {
      std::ifstream y(file);
      std::string line, image;
      double res = 0, ox = 0, oy = 0, occ = 0.65, fr = 0.196;
      bool negate = false;
      while (std::getline(y, line)) {
        const auto c = line.find(':');
        if (c == std::string::npos) continue;
        const std::string k = line.substr(0, c);
        std::string v = line.substr(c + 1);
        v.erase(0, v.find_first_not_of(" \t"));
        v.erase(v.find_last_not_of(" \t\r") + 1);
        if (k == "image") image = v;
        if (k == "resolution") res = std::stod(v);
        if (k == "negate") negate = v == "1" || v == "true" || v == "True";
        if (k == "occupied_thresh") occ = std::stod(v);
        if (k == "free_thresh") fr = std::stod(v);
        if (k == "origin") std::sscanf(v.c_str(), " [ %lf , %lf", &ox, &oy);
      }
      if (image.size() > 1 && (image.front() == '"' || image.front() == '\''))
        image = image.substr(1, image.size() - 2);
      mrpt::img::CImage img;
      if (!(res > 0) ||
          !img.loadFromFile((file.parent_path() / image).string(), 0))
        return u;
      u.x0 = ox;
      u.y0 = oy;
      u.res = res;
      u.w = img.getWidth();
      u.h = img.getHeight();
      u.cell.resize(u.w * u.h);
      for (std::size_t j = 0; j < u.h; ++j) {
        const auto* row = img.ptrLine<std::uint8_t>(u.h - 1 - j);
        for (std::size_t i = 0; i < u.w; ++i) {
          const int grey = negate ? 255 - row[i] : row[i];
          const double pr = (255.0 - grey) / 255.0;
          u.cell[j * u.w + i] = !(pr > occ) && !(pr < fr);
        }
      }
    }
  } catch (const std::exception&) {
    return UnknownCells{};
  }
  return u;
}

}  // namespace

namespace {
/// What both renderers take from the run besides its curves: the look
/// (sized for the longest key title), the time range, the followers
/// (robot indices), their results, the Burger's limits and footprint, the
/// trajectories' bounding box and the overview's view.
struct RunFacts {
  RunFacts(const OutputParams& out, const PlotRecorder& rec,
           const world::OccupancyWorld* world, const PlotContext& ctx)
      : names_(rec.names()), ctx_(ctx) {
    const auto& series = rec.series();
    std::size_t chars = 12;
    const auto utf8Length = [](const std::string& t) {
      return static_cast<std::size_t>(std::count_if(
          t.begin(), t.end(), [](char c) { return (c & 0xc0) != 0x80; }));
    };
    for (const auto& n : names_) chars = std::max(chars, utf8Length(n));
    chars = std::max(chars, utf8Length("limit ±2.84 rad/s"));
    look = lookFor(out, chars);
    if (!series.empty() && !series[0].t.empty()) {
      const auto te = series[0].ev.times();
      t0 = series[0].t.front();
      t1 = te.empty() ? series[0].t.back() : te.back();
      if (!(t1 > t0)) t1 = t0 + 1.0;
    }
    for (std::size_t i = 1; i < series.size(); ++i)
      if (!series[i].error.empty()) followers.push_back(i);
    if (ctx.scenario) {
      const auto& sat =
          ctx.scenario->components.get<formation::SaturationParams>(
              "saturation");
      max_v = sat.max_v_mps;
      max_w = sat.max_w_radps;
      const auto& b = ctx.scenario->burger;
      radius = b.footprintRadius();
      chassis_x = b.chassis_x_m;
    }
    for (const auto& sr : series)
      for (std::size_t k = 0; k < sr.x.size(); ++k) {
        x0 = std::min(x0, sr.x[k]);
        x1 = std::max(x1, sr.x[k]);
        y0 = std::min(y0, sr.y[k]);
        y1 = std::max(y1, sr.y[k]);
      }
    // The overview: the run's box (a point if nothing moved) or with
    // overview_extent = map the whole map, plus the margin.
    const double margin = out.plot.overview_margin_m;
    double a0 = x0, a1 = x1, b0 = y0, b1 = y1;
    if (a0 > a1) a0 = a1 = b0 = b1 = 0.0;
    if (world && out.plot.overview_extent == "map") {
      const world::Box bw = world->bounds();
      a0 = std::min(a0, bw.x_min + margin);
      a1 = std::max(a1, bw.x_max - margin);
      b0 = std::min(b0, bw.y_min + margin);
      b1 = std::max(b1, bw.y_max - margin);
    }
    vx0 = a0 - margin;
    vy0 = b0 - margin;
    w_m = a1 - a0 + 2 * margin;
    h_m = b1 - b0 + 2 * margin;
  }
  /// Robot i's figures in the run's result, or null.
  const sim::FollowerResult* result(std::size_t i) const {
    if (ctx_.result)
      for (const auto& f : ctx_.result->followers)
        if (f.name == names_[i]) return &f;
    return nullptr;
  }
  Look look;
  double t0 = 0.0, t1 = 1.0, max_v = 0.22, max_w = 2.84;
  std::vector<std::size_t> followers;
  double radius = 0.1125, chassis_x = 0.0;  ///< footprint [m]
  /// Every robot's samples' bounding box (x0 > x1: no samples).
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  /// The overview's (and the animation's) view: lower left corner, size.
  double vx0 = 0, vy0 = 0, w_m = 0, h_m = 0;

 private:
  const std::vector<std::string>& names_;
  const PlotContext& ctx_;
};

/// formation.mp4 beside stage/formation.gif, if ffmpeg is there (not a
/// dependency): its name joins `images` (true), or a note says why not.
bool makeMp4(const fs::path& stage, std::vector<std::string>& images,
             const PlotContext& ctx, std::ostream& err) {
  // Looked up first: a fork that finds no ffmpeg took 7-10 ms at the end
  // of every run.
  if (!programOnPath("ffmpeg")) {
    if (!ctx.quiet)
      err << "formsim: note: formation.mp4 not made (ffmpeg not on PATH)\n";
    return false;
  }
  const ProcessResult mp4 = runProcess(
      {"ffmpeg",        "-nostdin",   "-y",
       "-loglevel",     "error",      "-i",
       "formation.gif", "-an",        "-pix_fmt",
       "yuv420p",       "-vf",        "scale=trunc(iw/2)*2:trunc(ih/2)*2",
       "-threads",      "1",          "-fflags",
       "+bitexact",     "-flags:v",   "+bitexact",
       "-movflags",     "+faststart", "formation.mp4"},
      stage.string());
  std::error_code ec;
  if (mp4.ok() && fs::file_size(stage / "formation.mp4", ec) > 0 && !ec) {
    images.push_back("formation.mp4");
    return true;
  }
  if (!ctx.quiet)
    err << "formsim: note: formation.mp4 not made ("
        << (mp4.started ? "ffmpeg " + mp4.describe()
                        : std::string("ffmpeg not on PATH"))
        << ")\n";
  return false;
}

}  // namespace

// ------------------------------------------------------ native renderer --

namespace {

namespace fg = formsim::figure;

fg::Rgb rgbOf(std::size_t i) { return fg::Rgb::hex(detail::robotColourHex(i)); }

/// Work items of the native renderer, each writing its own file or frame
/// (`name`: what the profile calls it); the argument is the worker's number.
struct Task {
  std::string name;
  std::function<void(int)> run;
};
using Tasks = std::vector<Task>;

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Runs the tasks on up to four threads, each taking the next one left;
/// rethrows the first exception once all have stopped. With `cpu`, each
/// task's thread CPU time is added to its name's entry (in task order).
void runParallel(Tasks& tasks, PlotCpu* cpu) {
  const unsigned workers =
      std::max(1u, std::min({4u, std::thread::hardware_concurrency(),
                             static_cast<unsigned>(tasks.size())}));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex m;
  std::vector<double> spent(tasks.size(), 0.0);
  const auto work = [&](int id) {
    // The pool's threads run below the run's other outputs (the outputs'
    // thread catching up, the logs' and maps' last writes: the critical
    // path after the loop), so the figures take the cores those leave idle
    // first. Linux: a thread's own nice value (the caller's is left as it
    // is: it could not be raised back).
    if (id > 0) {
      const auto tid = static_cast<id_t>(gettid());
      errno = 0;
      const int was = getpriority(PRIO_PROCESS, tid);
      if (errno == 0 && was < 10) setpriority(PRIO_PROCESS, tid, 10);
    }
    for (;;) {
      const std::size_t i = next++;
      if (i >= tasks.size()) return;
      try {
        const double c0 = cpu ? threadCpuSeconds() : 0.0;
        tasks[i].run(id);
        if (cpu) spent[i] = threadCpuSeconds() - c0;
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
        next = tasks.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned w = 1; w < workers; ++w) pool.emplace_back(work, int(w));
  work(0);
  for (auto& t : pool) t.join();
  if (cpu)
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      auto it = std::find_if(cpu->begin(), cpu->end(), [&](const auto& e) {
        return e.first == tasks[i].name;
      });
      if (it == cpu->end()) it = cpu->insert(cpu->end(), {tasks[i].name, 0.0});
      it->second += spent[i];
    }
  tasks.clear();
  if (failure) std::rethrow_exception(failure);
}

/// Writes `bytes` to stage/name; a failure names out_dir/name, the file
/// the user asked for.
void writeStaged(const Staging& stage, const fs::path& out_dir,
                 const std::string& name, const std::string& bytes) {
  const std::string staged = (stage.dir / name).string(),
                    shown = (out_dir / name).string();
  try {
    writeFileAtomic(staged, bytes, ".part", OutputFile::Sync::later);
  } catch (const OutputError& e) {
    throw OutputError(shown, e.reason());
  }
  stage.sync->add(staged, shown);
}

/// Tasks drawing a figure's page in each format (base.png, .pdf, .svg).
void addPages(Tasks& tasks, const std::vector<fg::Format>& formats, int w,
              int h, double dpi, std::function<void(fg::Canvas&)> draw,
              const Staging& stage, const fs::path& out_dir,
              const std::string& base, std::vector<std::string>& images) {
  for (fg::Format f : formats) {
    const char* ext = f == fg::Format::png   ? ".png"
                      : f == fg::Format::pdf ? ".pdf"
                                             : ".svg";
    const std::string name = base + ext;
    images.push_back(name);
    tasks.push_back({name, [f, w, h, dpi, draw, &stage, out_dir, name](int) {
                       fg::Canvas c(f, w, h, dpi);
                       draw(c);
                       writeStaged(stage, out_dir, name, c.finish());
                     }});
  }
}

/// The smallest and largest finite value of several curves (only those
/// above 0 with `positive`).
std::pair<double, double> rangeOf(
    const std::vector<const std::vector<double>*>& ys, bool positive = false) {
  double lo = 1e300, hi = -1e300;
  for (const auto* y : ys)
    for (double v : *y)
      if (std::isfinite(v) && (!positive || v > 0)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (lo > hi) lo = hi = 0;
  return {lo, hi};
}

/// A rectangle shrunk about its centre to the proportions w_m : h_m.
fg::Area fitArea(fg::Area a, double w_m, double h_m) {
  if (!(w_m > 0) || !(h_m > 0)) return a;
  const double s = std::min(a.w() / w_m, a.h() / h_m);
  const double cx = 0.5 * (a.l + a.r), cy = 0.5 * (a.t + a.b);
  return {cx - 0.5 * s * w_m, cy - 0.5 * s * h_m, cx + 0.5 * s * w_m,
          cy + 0.5 * s * h_m};
}

/// formation.gif's view in each frame: the plot area (the frame's box
/// shrunk to the view's proportions), the view's size (m) and each
/// frame's lower left corner. run: the run's box (x0, y0, w, h) in every
/// frame. follow: a window of one size for the whole animation (the
/// largest extent the robots take at any frame plus animation_margin_m
/// each side, at least animation_window_min_m, widened to the box's
/// proportions) centred on the robots' bounding box in each frame.
struct AnimationViews {
  fg::Area area;
  double w_m = 1, h_m = 1;
  std::vector<double> x0, y0;  // per frame
  bool moving = false;
};

AnimationViews animationViews(const std::vector<PlotRecorder::Series>& series,
                              const std::vector<std::size_t>& at,
                              std::size_t frames, const fg::Area& box,
                              const PlotParams& pp, double x0, double y0,
                              double w, double h) {
  AnimationViews v;
  const std::size_t n = series[0].t.size();
  if (pp.animation_view == "run") {
    v.area = fitArea(box, w, h);
    v.w_m = w;
    v.h_m = h;
    v.x0.assign(frames + 1, x0);
    v.y0.assign(frames + 1, y0);
    return v;
  }
  // The robots' box at sample k: (x0, y0, x1, y1).
  const auto boxAt = [&](std::size_t k) {
    std::array<double, 4> b{1e300, 1e300, -1e300, -1e300};
    for (const auto& s : series) {
      b[0] = std::min(b[0], s.x[k]);
      b[1] = std::min(b[1], s.y[k]);
      b[2] = std::max(b[2], s.x[k]);
      b[3] = std::max(b[3], s.y[k]);
    }
    return b;
  };
  double ew = 0, eh = 0;
  for (std::size_t k : at) {
    const auto b = boxAt(k);
    ew = std::max(ew, b[2] - b[0]);
    eh = std::max(eh, b[3] - b[1]);
  }
  double vw =
      std::max(ew + 2 * pp.animation_margin_m, pp.animation_window_min_m);
  double vh =
      std::max(eh + 2 * pp.animation_margin_m, pp.animation_window_min_m);
  // Widened to the box's proportions: the window fills the frame.
  if (vw / vh < box.w() / box.h())
    vw = vh * box.w() / box.h();
  else
    vh = vw * box.h() / box.w();
  v.area = box;
  v.w_m = vw;
  v.h_m = vh;
  v.moving = true;
  for (std::size_t f = 0; f <= frames; ++f) {
    const auto b = boxAt((n - 1) * f / frames);
    v.x0.push_back(0.5 * (b[0] + b[2]) - 0.5 * vw);
    v.y0.push_back(0.5 * (b[1] + b[3]) - 0.5 * vh);
  }
  return v;
}

bool writePlotsNative(const std::string& out_dir, const OutputParams& out,
                      const PlotRecorder& rec,
                      const world::OccupancyWorld* world,
                      const PlotContext& ctx) {
  const fs::path dir(out_dir);
  const Staging stage = Staging::make(dir);
  const auto& names = rec.names();
  const auto& series = rec.series();
  const PlotParams& pp = out.plot;
  const RunFacts facts(out, rec, world, ctx);
  const Look& look = facts.look;
  const double t0 = facts.t0, t1 = facts.t1, max_v = facts.max_v,
               max_w = facts.max_w;
  const std::vector<std::size_t>& followers = facts.followers;
  const auto resultOf = [&](std::size_t i) { return facts.result(i); };
  const double font = look.font_pt * look.dpi / 72.0;  // px
  const double lw = look.lw * look.dpi / 96.0;         // px
  const double msize = (look.paper ? 0.45 : 0.55) * font;
  const fg::Rgb black{0, 0, 0}, grey40 = fg::Rgb::hex("#404040"),
                                grey70 = fg::Rgb::hex("#707070"),
                                grey90 = fg::Rgb::hex("#909090");
  const auto marker = [](std::size_t i) {
    return static_cast<fg::Marker>(pointType(i));
  };
  const auto dashOf = [](std::size_t i) {
    return static_cast<fg::Dash>(dashType(i));
  };

  const std::size_t cols = look.columns();
  // A decimated curve: its kept times and values.
  struct Curve {
    std::vector<double> t, y;
  };
  const auto curveOf = [&](const Envelope& e, double floor) {
    const auto t = e.times();
    const auto y = e.values();
    Curve c;
    for (std::size_t k : decimateMinMax(t, y, t0, t1, cols)) {
      c.t.push_back(t[k]);
      c.y.push_back(std::isnan(y[k]) ? y[k] : std::max(y[k], floor));
    }
    return c;
  };
  double err_floor = 1e300;
  for (std::size_t i : followers)
    for (double v : series[i].eerror.values())
      if (v > 0) err_floor = std::min(err_floor, v);
  err_floor = err_floor < 1e300 ? std::max(err_floor, 1e-6) : 1e-6;
  const double lowest = -1e300;
  std::vector<Curve> cv(series.size()), cw(series.size()), cxe(series.size()),
      cye(series.size()), ce(series.size()), cth(series.size()),
      ccv(series.size()), ccw(series.size());
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    cv[i] = curveOf(s.ev, lowest);
    cw[i] = curveOf(s.ew, lowest);
    if (s.error.empty()) continue;
    cxe[i] = curveOf(s.ex_e, lowest);
    cye[i] = curveOf(s.ey_e, lowest);
    ce[i] = curveOf(s.eerror, err_floor);
    cth[i] = curveOf(s.etheta_e, lowest);
    ccv[i] = curveOf(s.ecmd_v, lowest);
    ccw[i] = curveOf(s.ecmd_w, lowest);
  }
  const double x0 = facts.x0, x1 = facts.x1, y0 = facts.y0, y1 = facts.y1;
  // Paths thinned to a pixel of the view (the curves' resolution).
  const double eps = std::max(x1 - x0, y1 - y0) / look.w_px;
  std::vector<Curve> path(series.size());
  for (std::size_t i = 0; i < series.size(); ++i)
    for (std::size_t k : thinPath(series[i].x, series[i].y, eps)) {
      path[i].t.push_back(series[i].x[k]);
      path[i].y.push_back(series[i].y[k]);
    }
  const auto every = [&](std::size_t n) {
    return std::max<std::size_t>(1, n / 6);
  };
  const fg::AxesStyle axstyle{font, lw, look.paper ? 5 : 8, look.paper ? 4 : 6};
  fg::KeyStyle keystyle;
  keystyle.font = font;
  keystyle.sample = (look.paper ? 1.5 : 2.5) * font;
  keystyle.columns = look.paper ? look.key_cols : 1;
  keystyle.boxed = !look.paper;
  const auto robotEntry = [&](std::size_t i, bool dashed_by_robot) {
    fg::KeyEntry e;
    e.text = names[i];
    e.stroke = {rgbOf(i), lw, dashed_by_robot ? dashOf(i) : fg::Dash::solid};
    e.marker = marker(i);
    e.marker_colour = rgbOf(i);
    e.marker_size = msize;
    return e;
  };
  // The page's layout: the plot area (px) of a figure of height factor h
  // and, on screen, the title and the key right of the area; paper: the
  // key in rows above it.
  const double W = look.w_px;
  struct Layout {
    fg::Area area;
    double H;
  };
  const auto layout = [&](double h, fg::Canvas* c,
                          const std::vector<fg::KeyEntry>& key,
                          const std::string& title) {
    const double H = std::round(look.h_px * h);
    double top = 0;
    const double line = 1.3 * look.font_pt / look.heightPt(h);
    if (look.paper) {
      const auto rows = (key.size() + std::size_t(look.key_cols) - 1) /
                        std::size_t(look.key_cols);
      top = 1.0 - (double(rows) + 0.4) * line;
    } else {
      top = 1.0 - 2.2 * line;
    }
    const fg::Area a{look.l * W, (1 - top) * H, look.r * W,
                     (1 - bottomOf(look, h)) * H};
    if (c) {
      if (look.paper) {
        const fg::Pt ks = fg::keySize(*c, key, keystyle);
        fg::drawKey(*c, 0.5 * (W - ks.x), 0.005 * H, key, keystyle);
      } else {
        c->text(title, 0.5 * (a.l + a.r), 0.5 * a.t, font, black,
                fg::HAlign::centre, fg::VAlign::middle);
        fg::drawKey(*c, (look.r + 0.01) * W, a.t, key, keystyle);
      }
    }
    return Layout{a, H};
  };
  // The vector pages first: they take longest.
  std::vector<fg::Format> formats;
  for (const auto& [name, f] :
       {std::pair<const char*, fg::Format>{"pdf", fg::Format::pdf},
        {"svg", fg::Format::svg},
        {"png", fg::Format::png}})
    if (std::find(pp.formats.begin(), pp.formats.end(), name) !=
        pp.formats.end())
      formats.push_back(f);
  std::vector<std::string> images;
  Tasks tasks;

  // The map (walls black, unknown grey, free white) as grey pixels over
  // a view (lower left corner, size in m) at up to max_px across.
  const UnknownCells unknown = world && ctx.scenario
                                   ? unknownCells(ctx.scenario->world_path)
                                   : UnknownCells{};
  const auto mapImage = [&](double x0m, double y0m, double wm, double hm,
                            double max_px) {
    MapImage g;
    if (!world || !(wm > 0) || !(hm > 0)) return g;
    const world::Box bounds = world->bounds();
    const double px = std::max(world->resolution(), std::max(wm, hm) / max_px);
    g.w = std::max(1, static_cast<int>(std::ceil(wm / px)));
    g.h = std::max(1, static_cast<int>(std::ceil(hm / px)));
    g.px.resize(std::size_t(g.w) * std::size_t(g.h));
    for (int r = 0; r < g.h; ++r)
      for (int c = 0; c < g.w; ++c) {
        const double x = x0m + (c + 0.5) * wm / g.w,
                     y = y0m + (g.h - r - 0.5) * hm / g.h;
        std::uint8_t& v =
            g.px[std::size_t(r) * std::size_t(g.w) + std::size_t(c)];
        // Beyond the map's edge nothing is drawn (the world counts it as
        // occupied, so that no robot leaves it).
        const bool outside = x < bounds.x_min || x > bounds.x_max ||
                             y < bounds.y_min || y > bounds.y_max;
        v = outside                 ? 255
            : unknown.at(x, y)      ? 205
            : world->occupied(x, y) ? 0
                                    : 255;
        g.walls = g.walls || v == 0;
        g.unknown = g.unknown || v == 205;
      }
    return g;
  };
  // Key entries for what the map shows: walls, unknown space.
  const auto mapEntries = [&](const MapImage& g,
                              std::vector<fg::KeyEntry>& key) {
    fg::KeyEntry e;
    e.box = true;
    if (g.walls) {
      e.text = "wall";
      key.push_back(e);
    }
    if (g.unknown) {
      e.text = "unknown";
      e.fill = fg::Rgb::hex("#cdcdcd");
      key.push_back(e);
    }
  };

  // 1. Trajectories over the map's walls, equal axes, start (open circle)
  // and end (triangle) markers.
  {
    std::vector<fg::KeyEntry> key;
    for (std::size_t i = 0; i < names.size(); ++i)
      key.push_back(robotEntry(i, true));
    // The axes for a layout's area; the map's entries join the key (the
    // paper preset's key rows change the area: the axes are made again).
    const auto axesFor = [&](const fg::Area& area, fg::Axis& ax, fg::Axis& ay) {
      ax = {x0, x1, false, "x [m]"};
      ay = {y0, y1, false, "y [m]"};
      fg::niceRange(ax.lo, ax.hi, axstyle.x_ticks);
      fg::niceRange(ay.lo, ay.hi, axstyle.y_ticks);
      fg::equalScale(area, ax, ay);
      return mapImage(ax.lo, ay.lo, ax.hi - ax.lo, ay.hi - ay.lo, area.w());
    };
    fg::Axis ax, ay;
    mapEntries(axesFor(layout(1.0, nullptr, key, "").area, ax, ay), key);
    const Layout L = layout(1.0, nullptr, key, "");
    const auto map = std::make_shared<MapImage>(axesFor(L.area, ax, ay));
    addPages(
        tasks, formats, int(W), int(L.H), look.dpi,
        [&, key, L, ax, ay, map](fg::Canvas& c) {
          layout(1.0, &c, key, "Trajectories (ground truth)");
          fg::Axes a(c, L.area, ax, ay, axstyle);
          a.draw();
          if (!map->px.empty())
            c.greyImage(map->px, map->w, map->h, L.area.l, L.area.t, L.area.w(),
                        L.area.h(), true);
          for (std::size_t i = 0; i < names.size(); ++i) {
            const auto& p = path[i];
            a.curve(p.t, p.y, {rgbOf(i), lw, dashOf(i)}, marker(i),
                    every(p.t.size()), msize);
            if (p.t.empty()) continue;
            a.clip();
            c.marker(a.at(p.t.front(), p.y.front()), fg::Marker::circle_open,
                     1.8 * msize, rgbOf(i), lw);
            c.marker(a.at(p.t.back(), p.y.back()), fg::Marker::triangle,
                     1.8 * msize, rgbOf(i), lw);
            a.unclip();
          }
          a.border();
        },
        stage, dir, "trajectories", images);
  }

  // 2. Tracking errors: four panels sharing one plot area's left and right.
  if (!followers.empty()) {
    const double h = look.paper ? 1.9 : 1.45;
    std::vector<fg::KeyEntry> key;
    for (std::size_t i : followers) key.push_back(robotEntry(i, true));
    {
      // The settle times: upright lines in each follower's colour and
      // dashes (the threshold, dotted, is labelled where it is drawn).
      fg::KeyEntry e;
      e.text = "settle time";
      e.vertical = true;
      e.stroke = {grey40, lw, fg::Dash::dashed};
      key.push_back(e);
    }
    const Layout L = layout(h, nullptr, key, "");
    double thr = -1;
    for (std::size_t i : followers)
      if (const auto* r = resultOf(i)) thr = r->settle_threshold_m;
    addPages(
        tasks, formats, int(W), int(L.H), look.dpi,
        [&, key, L, h, thr](fg::Canvas& c) {
          layout(h, &c, key, "Tracking errors (ground truth, follower frame)");
          const double gap = 0.012 * L.H;
          const double ph = L.area.h() / 4.0;
          const std::vector<Curve>* data[4] = {&cxe, &cye, &ce, &cth};
          const char* labels[4] = {"x_e [m]", "y_e [m]", "|e| [m]",
                                   "θ_e [rad]"};
          for (int p = 0; p < 4; ++p) {
            const fg::Area pa{L.area.l, L.area.t + p * ph, L.area.r,
                              L.area.t + (p + 1) * ph - (p < 3 ? gap : 0)};
            std::vector<const std::vector<double>*> ys;
            for (std::size_t i : followers) ys.push_back(&(*data[p])[i].y);
            fg::Axis ax{t0, t1, false, p == 3 ? "t [s]" : "", p == 3};
            fg::Axis ay{0, 1, p == 2, labels[p]};
            if (p == 2) {
              auto [lo, hi] = rangeOf(ys, true);
              if (thr > 0) hi = std::max(hi, thr);
              lo = std::max(std::min(lo, err_floor) * 0.8, 1e-12);
              hi = std::max(hi, lo * 10);
              ay.lo = std::pow(10.0, std::floor(std::log10(lo)));
              ay.hi = std::pow(10.0, std::ceil(std::log10(hi)));
            } else {
              auto [lo, hi] = rangeOf(ys);
              fg::niceRange(lo, hi, 4);
              ay.lo = lo;
              ay.hi = hi;
            }
            fg::AxesStyle st = axstyle;
            st.y_ticks = 4;
            st.top_label = p == 0;
            fg::Axes a(c, pa, ax, ay, st);
            a.draw();
            for (std::size_t i : followers) {
              const Curve& cu = (*data[p])[i];
              a.curve(cu.t, cu.y, {rgbOf(i), lw, dashOf(i)}, marker(i),
                      cols / 6 + 1, msize, i * cols / 24);
            }
            if (p == 2) {
              for (std::size_t i : followers)
                if (const auto* r = resultOf(i); r && r->settle_time_s) {
                  a.vline(*r->settle_time_s, {rgbOf(i), 0.7 * lw, dashOf(i)});
                  a.clip();
                  c.marker(a.at(*r->settle_time_s, thr), marker(i), 1.5 * msize,
                           rgbOf(i), lw);
                  a.unclip();
                }
              if (thr > 0) {
                a.hline(thr, {grey40, lw, fg::Dash::dotted});
                char b[64];
                std::snprintf(b, sizeof b, "settle threshold %.3g m", thr);
                c.text(b, pa.r - 0.5 * font, a.Y(thr) - 0.3 * font, font,
                       grey40, fg::HAlign::right, fg::VAlign::bottom);
              }
            }
            a.border();
          }
        },
        stage, dir, "tracking_errors", images);
  }

  // 3-4. Velocities: measured (solid, points), commanded (dashed), limits.
  for (int q = 0; q < 2; ++q) {
    const double lim = q == 0 ? max_v : max_w;
    std::vector<fg::KeyEntry> key;
    for (std::size_t i = 0; i < names.size(); ++i)
      key.push_back(robotEntry(i, false));
    fg::KeyEntry e;
    e.text = "measured";
    e.stroke = {black, lw, fg::Dash::solid};
    key.push_back(e);
    e.text = "commanded";
    e.stroke.dash = fg::Dash::dashed;
    key.push_back(e);
    char b[64];
    std::snprintf(b, sizeof b, "limit ±%g %s", lim, q == 0 ? "m/s" : "rad/s");
    e.text = b;
    e.stroke = {grey70, lw, fg::Dash::dotted};
    key.push_back(e);
    const Layout L = layout(1.0, nullptr, key, "");
    addPages(
        tasks, formats, int(W), int(L.H), look.dpi,
        [&, key, L, q, lim](fg::Canvas& c) {
          const std::vector<Curve>& meas = q == 0 ? cv : cw;
          const std::vector<Curve>& cmd = q == 0 ? ccv : ccw;
          layout(1.0, &c, key, q == 0 ? "Linear velocity" : "Angular velocity");
          std::vector<const std::vector<double>*> ys;
          for (std::size_t i = 0; i < names.size(); ++i) {
            ys.push_back(&meas[i].y);
            ys.push_back(&cmd[i].y);
          }
          auto [lo, hi] = rangeOf(ys);
          lo = std::min(lo, -lim);
          hi = std::max(hi, lim);
          fg::niceRange(lo, hi, axstyle.y_ticks);
          fg::Axes a(c, L.area, {t0, t1, false, "t [s]"},
                     {lo, hi, false, q == 0 ? "v [m/s]" : "ω [rad/s]"},
                     axstyle);
          a.draw();
          for (std::size_t i = 0; i < names.size(); ++i) {
            a.curve(meas[i].t, meas[i].y, {rgbOf(i), lw, fg::Dash::solid},
                    marker(i), cols / 6 + 1, msize, i * cols / 24);
            if (!series[i].error.empty())
              a.curve(cmd[i].t, cmd[i].y, {rgbOf(i), lw, fg::Dash::dashed});
          }
          a.hline(lim, {grey70, lw, fg::Dash::dotted});
          a.hline(-lim, {grey70, lw, fg::Dash::dotted});
          a.border();
        },
        stage, dir, q == 0 ? "linear_velocity" : "angular_velocity", images);
  }

  // 5. Overview: the map (walls black, unknown grey) around the run (or
  // all of it), every trajectory, start (circle) and end pose (footprint to
  // scale, arrow along the heading).
  const double radius = facts.radius, chassis_x = facts.chassis_x;
  const double vx0 = facts.vx0, vy0 = facts.vy0, w_m = facts.w_m,
               h_m = facts.h_m;
  tasks.push_back(
      {"overview.png", [&](int) {
         const double ov_w = look.w_px;
         std::vector<fg::KeyEntry> key;
         for (std::size_t i = 0; i < names.size(); ++i) {
           if (series[i].t.empty()) continue;
           fg::KeyEntry e;
           e.text = names[i];
           e.stroke = {rgbOf(i), 2 * lw / look.lw, dashOf(i)};
           key.push_back(e);
         }
         {
           fg::KeyEntry e;
           e.text = "start";
           e.line = false;
           e.marker = fg::Marker::circle_open;
           e.marker_size = 1.8 * msize;
           e.stroke.width = lw;
           key.push_back(e);
           e = {};
           e.text = "end (footprint, heading)";
           e.circle = true;
           e.stroke = {black, lw, fg::Dash::solid};
           key.push_back(e);
         }
         // Room: left for the y tics and label, below for the x ones (and the
         // key), above for the title; the canvas takes the view's proportions.
         const double left = 5.5 * font, right = 1.5 * font;
         const double top = look.paper ? 1.0 * font : 2.6 * font;
         const MapImage map = mapImage(vx0, vy0, w_m, h_m, ov_w - left - right);
         mapEntries(map, key);  // only what the view shows
         const auto heightFor = [&](double bottom) {
           return std::clamp(
               std::round((ov_w - left - right) * h_m / w_m + top + bottom),
               0.25 * ov_w, 1.6 * ov_w);
         };
         const auto areaFor = [&](double h, double bottom) {
           return fitArea({left, top, ov_w - right, h - bottom}, w_m, h_m);
         };
         // The key inside the map's top left corner if it fits there (and
         // the map is not a wide strip), else below it in as many columns
         // as the page's width takes: never cut by the page's edge.
         fg::KeyStyle ks = keystyle;
         ks.boxed = true;
         ks.columns = 1;
         fg::Canvas probe(fg::Format::pixels, 8, 8, look.dpi);
         double bottom = 3.6 * font, ov_h = heightFor(bottom);
         fg::Area area = areaFor(ov_h, bottom);
         const fg::Pt inside = fg::keySize(probe, key, ks);
         const bool key_below = w_m > 1.6 * h_m || inside.x > area.w() - font ||
                                inside.y > area.h() - font;
         if (key_below) {
           ks.columns = int(key.size());
           ks.columns = fg::fitKeyColumns(probe, key, ks, ov_w - font);
           bottom += fg::keySize(probe, key, ks).y + 0.8 * font;
           ov_h = heightFor(bottom);
           area = areaFor(ov_h, bottom);
         }
         fg::Canvas c(fg::Format::png, int(ov_w), int(ov_h), look.dpi);
         fg::Axes a(c, area, {vx0, vx0 + w_m, false, "x [m]"},
                    {vy0, vy0 + h_m, false, "y [m]"}, axstyle);
         a.draw();
         if (!map.px.empty())
           c.greyImage(map.px, map.w, map.h, area.l, area.t, area.w(), area.h(),
                       true);
         if (!look.paper)
           c.text("The run (ground truth)", 0.5 * (area.l + area.r),
                  0.5 * area.t, font, black, fg::HAlign::centre,
                  fg::VAlign::middle);
         a.clip();
         const double m_px = area.w() / w_m;
         for (std::size_t i = 0; i < names.size(); ++i) {
           const auto& sr = series[i];
           if (sr.t.empty()) continue;
           a.curve(path[i].t, path[i].y,
                   {rgbOf(i), 2 * lw / look.lw, dashOf(i)});
           c.marker(a.at(sr.x.front(), sr.y.front()), fg::Marker::circle_open,
                    1.8 * msize, rgbOf(i), lw);
           const double th = sr.theta.back();
           const fg::Pt centre = a.at(sr.x.back() + chassis_x * std::cos(th),
                                      sr.y.back() + chassis_x * std::sin(th));
           c.circle(centre, radius * m_px, {rgbOf(i), lw, fg::Dash::solid});
           c.arrow(a.at(sr.x.back(), sr.y.back()),
                   a.at(sr.x.back() + 2.5 * radius * std::cos(th),
                        sr.y.back() + 2.5 * radius * std::sin(th)),
                   {rgbOf(i), 2 * lw / look.lw, fg::Dash::solid}, 0.8 * font);
         }
         a.unclip();
         a.border();
         if (key_below) {
           const fg::Pt s = fg::keySize(c, key, ks);
           fg::drawKey(c, std::max(0.0, 0.5 * (ov_w - s.x)),
                       ov_h - s.y - 0.4 * font, key, ks);
         } else {
           fg::drawKey(c, area.l + 0.5 * font, area.t + 0.5 * font, key, ks);
         }
         writeStaged(stage, dir, "overview.png", c.finish());
       }});
  images.push_back("overview.png");
  // 6. The formation moving: an animated GIF of full frames (640 x 480,
  // frame 0 at t = 0): footprints to scale with headings, slots (x), links
  // from each leader to its followers, trails.
  bool gif = false;
  if (out.animation && !series.empty() && series[0].t.size() > 1) {
    gif = true;
    const int GW = 640, GH = 480;
    const double gf = 13;  // px
    const std::size_t n = series[0].t.size();
    const auto frames = static_cast<std::size_t>(out.animation_frames);
    const std::size_t m = std::min(n, 8 * frames + 1);
    std::vector<std::size_t> at(m);
    for (std::size_t j = 0; j < m; ++j) at[j] = (n - 1) * j / (m - 1);
    std::vector<fg::KeyEntry> key;
    for (std::size_t i = 0; i < names.size(); ++i) {
      fg::KeyEntry e;
      e.text = names[i];
      e.stroke = {rgbOf(i), 1.5, fg::Dash::solid};
      e.marker = fg::Marker::circle;
      e.marker_colour = rgbOf(i);
      e.marker_size = 8;
      key.push_back(e);
    }
    {
      fg::KeyEntry e;
      e.text = "slot";
      e.line = false;
      e.marker = fg::Marker::cross;
      e.marker_size = 9;
      e.stroke.width = 2;
      key.push_back(e);
      e = {};
      e.text = "link";
      e.stroke = {grey90, 1.5, fg::Dash::solid};
      key.push_back(e);
      e = {};
      char b[64];
      std::snprintf(b, sizeof b, "r = %.3g m", radius);
      e.text = b;
      e.circle = true;
      e.stroke = {black, 2, fg::Dash::solid};
      key.push_back(e);
      if (pp.animation_scans) {
        e = {};
        e.text = "scan";
        e.line = false;
        e.marker = fg::Marker::circle;
        e.marker_colour = fg::Rgb::hex("#1f9e89");
        e.marker_size = 4;
        key.push_back(e);
      }
    }
    fg::KeyStyle ks;
    ks.font = gf;
    ks.sample = 1.6 * gf;
    fg::Canvas probe(fg::Format::pixels, 8, 8);
    const fg::Pt kz = fg::keySize(probe, key, ks);
    // The frames' plot area, and the view (m) it shows in each frame.
    const fg::Area box{4.8 * gf, 2.2 * gf, GW - kz.x - 1.2 * gf, GH - 3.4 * gf};
    const AnimationViews views =
        animationViews(series, at, frames, box, pp, vx0, vy0, w_m, h_m);
    const fg::Area area = views.area;
    // The palette: the figure's own colours, exact.
    std::vector<fg::Rgb> palette{{1, 1, 1}, black};
    for (std::size_t i = 0; i < names.size() && i < 11; ++i)
      palette.push_back(rgbOf(i));
    for (const char* h : {"#909090", "#d9d9d9", "#cdcdcd", "#1f9e89"})
      palette.push_back(fg::Rgb::hex(h));
    const fg::GifWriter g(GW, GH, 8, palette);
    const fg::AxesStyle gs{gf, 1.0, 6, 5};
    const double m_px = area.w() / views.w_m;
    // A fixed view's map is made once; a moving one's per frame.
    const MapImage fixed_map = views.moving
                                   ? MapImage{}
                                   : mapImage(views.x0[0], views.y0[0],
                                              views.w_m, views.h_m, area.w());
    std::vector<std::size_t> frame_j(frames + 1);
    for (std::size_t f = 0; f <= frames; ++f) {
      const std::size_t k = (n - 1) * f / frames;
      std::size_t j = 0;
      while (j + 1 < m && at[j + 1] <= k) ++j;
      frame_j[f] = j;
    }
    std::vector<std::string> encoded(frames + 1);
    for (std::size_t f = 0; f <= frames; ++f)
      tasks.push_back(
          {"formation.gif frames", [&, f](int) {
             const std::size_t k = (n - 1) * f / frames;
             const double fx0 = views.x0[f], fy0 = views.y0[f];
             fg::Canvas c(fg::Format::pixels, GW, GH);
             fg::Axes a(c, area, {fx0, fx0 + views.w_m, false, "x [m]"},
                        {fy0, fy0 + views.h_m, false, "y [m]"}, gs);
             a.draw();
             const MapImage own = views.moving ? mapImage(fx0, fy0, views.w_m,
                                                          views.h_m, area.w())
                                               : MapImage{};
             const MapImage& map = views.moving ? own : fixed_map;
             if (!map.px.empty())
               c.greyImage(map.px, map.w, map.h, area.l, area.t, area.w(),
                           area.h(), true);
             fg::drawKey(c, area.r + 0.8 * gf, area.t, key, ks);
             char b[64];
             std::snprintf(b, sizeof b, "t = %.1f s", series[0].t[k]);
             c.text(b, 0.5 * (area.l + area.r), 0.5 * area.t, gf, black,
                    fg::HAlign::centre, fg::VAlign::middle);
             a.clip();
             // Trails: each robot's samples up to this frame.
             for (std::size_t i = 0; i < series.size(); ++i) {
               std::vector<double> tx, ty;
               for (std::size_t q = 0; q <= frame_j[f]; ++q) {
                 tx.push_back(series[i].x[at[q]]);
                 ty.push_back(series[i].y[at[q]]);
               }
               if (tx.size() > 1)
                 a.curve(tx, ty, {rgbOf(i), 1, fg::Dash::solid});
             }
             if (pp.animation_scans && k < rec.scans().size())
               for (const Point2& q : rec.scans()[k])
                 c.marker(a.at(q.x, q.y), fg::Marker::circle, 3,
                          fg::Rgb::hex("#1f9e89"), 1);
             for (std::size_t i = 1; i < series.size(); ++i) {
               const auto& s = series[i];
               if (s.slot_x.size() <= k || s.leader < 0) continue;
               const auto& l = series[static_cast<std::size_t>(s.leader)];
               c.segment(a.at(l.x[k], l.y[k]), a.at(s.x[k], s.y[k]),
                         {grey90, 1.5, fg::Dash::solid});
             }
             for (std::size_t i = 0; i < series.size(); ++i) {
               const auto& s = series[i];
               const double th = s.theta[k];
               c.circle(a.at(s.x[k] + chassis_x * std::cos(th),
                             s.y[k] + chassis_x * std::sin(th)),
                        radius * m_px, {rgbOf(i), 2, fg::Dash::solid});
               c.arrow(a.at(s.x[k], s.y[k]),
                       a.at(s.x[k] + 4 * radius * std::cos(th),
                            s.y[k] + 4 * radius * std::sin(th)),
                       {rgbOf(i), 2, fg::Dash::solid}, 8);
             }
             for (std::size_t i = 1; i < series.size(); ++i) {
               const auto& s = series[i];
               if (s.slot_x.size() <= k || s.leader < 0) continue;
               c.marker(a.at(s.slot_x[k], s.slot_y[k]), fg::Marker::cross, 9,
                        rgbOf(i), 2);
             }
             a.unclip();
             a.border();
             encoded[f] = g.encode(c);
           }});
    // The figures' pages and the frames in one pool (the frames taken as
    // the pages run out).
    runParallel(tasks, ctx.cpu);
    writeStaged(stage, dir, "formation.gif", g.file(encoded));
    images.push_back("formation.gif");
  }
  runParallel(tasks, ctx.cpu);  // the pages, if there is no animation

  std::ostream& err = ctx.log ? *ctx.log : std::cerr;
  if (gif && makeMp4(stage.dir, images, ctx, err))
    stage.sync->add((stage.dir / "formation.mp4").string(),
                    (dir / "formation.mp4").string());
  // Every file went through the syncer: on disk once it is done, so the
  // renames alone put them in place.
  stage.sync->wait();
  for (const auto& im : images)
    commitSyncedFile((stage.dir / im).string(), (dir / im).string());
  return true;
}

}  // namespace

void warmUpPlots(const OutputParams& out) {
  const Look look = lookFor(out, 12);
  // The figures' text size and the animation's (13 px).
  formsim::figure::warmUp({look.font_pt * look.dpi / 72.0, 13.0});
}

bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world,
                const PlotContext& ctx) {
  try {
    return writePlotsNative(out_dir, out, rec, world, ctx);
  } catch (const OutputError&) {
    throw;
  } catch (const std::exception& e) {
    // Drawing failed (cairo, memory): the run's other outputs stand.
    (ctx.log ? *ctx.log : std::cerr)
        << "formsim: warning: plots not made: " << e.what() << "\n";
    return false;
  }
}

}  // namespace formsim::io
