#include "figures.h"

#include <mrpt/img/CImage.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <utility>

#include "formsim/config/ini.h"
#include "formsim/formation/controller.h"
#include "formsim/world/world.h"
#include "palette.h"

namespace fs = std::filesystem;

namespace formsim::io::detail {

namespace fg = formsim::figure;

std::size_t Look::columns() const {
  return static_cast<std::size_t>(std::ceil((r - l) * w_px));
}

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

namespace {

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

/// A map drawn under a figure: grey pixels, row 0 at the top, and what
/// they show.
struct MapImage {
  std::shared_ptr<figure::GreyMap> map;  // null: no world
  bool walls = false, unknown = false;
};

/// The unknown cells of the map a world was built from (P(occupied) = 0.5
/// there: ROS map_server grey, MRPT's unobserved cells), which the world
/// itself does not keep (it is occupied or free). Read again from the
/// world's gridmap or ROS map for the overview, by the rules of
/// libs/world's loaders; best effort: empty if the map cannot be read again
/// (or is an image or empty world), and the overview then draws no grey.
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

fg::Rgb rgbOf(std::size_t i) { return fg::Rgb::hex(robotColourHex(i)); }
fg::Marker markerOf(std::size_t i) {
  return static_cast<fg::Marker>(pointType(i));
}
fg::Dash dashOf(std::size_t i) { return static_cast<fg::Dash>(dashType(i)); }

const fg::Rgb kBlack{0, 0, 0};
const fg::Rgb kGrey40 = fg::Rgb::hex("#404040");
const fg::Rgb kGrey70 = fg::Rgb::hex("#707070");
const fg::Rgb kGrey90 = fg::Rgb::hex("#909090");
const fg::Rgb kScan = fg::Rgb::hex("#1f9e89");

/// A decimated curve: its kept times and values.
struct Curve {
  std::vector<double> t, y;
};

}  // namespace

struct RunFigures::Data {
  Data(const OutputParams& out, const PlotRecorder& r,
       const world::OccupancyWorld* w, const PlotContext& c)
      : rec(r),
        world(w),
        pp(out.plot),
        facts(out, r, w, c),
        look(facts.look),
        font(look.font_pt * look.dpi / 72.0),
        lw(look.lw * look.dpi / 96.0),
        msize((look.paper ? 0.45 : 0.55) * font),
        axstyle{font, lw, look.paper ? 5 : 8, look.paper ? 4 : 6} {
    keystyle.font = font;
    keystyle.sample = (look.paper ? 1.5 : 2.5) * font;
    keystyle.columns = look.paper ? look.key_cols : 1;
    keystyle.boxed = !look.paper;
    if (w && c.scenario) unknown = unknownCells(c.scenario->world_path);
    makeCurves();
    makePaths();
    if (out.animation && !r.series().empty() && r.series()[0].t.size() > 1)
      makeAnimation(static_cast<std::size_t>(out.animation_frames));
  }

  const PlotRecorder& rec;
  const world::OccupancyWorld* world;
  const PlotParams& pp;
  const RunFacts facts;
  const Look& look;
  const double font, lw, msize;  // px
  const fg::AxesStyle axstyle;
  fg::KeyStyle keystyle;
  UnknownCells unknown;
  double err_floor = 1e-6;
  std::vector<Curve> cv, cw, cxe, cye, ce, cth, ccv, ccw, path;
  // formation.gif
  static constexpr double kGifFont = 13;  // px
  std::size_t frames = 0, samples = 0;
  std::vector<std::size_t> at, frame_j;  // trail samples; per frame the last
  std::vector<fg::KeyEntry> gif_key;
  fg::KeyStyle gif_ks;
  AnimationViews views;
  MapImage fixed_map;  // the view's map when it does not move

  const std::vector<PlotRecorder::Series>& series() const {
    return rec.series();
  }
  const std::vector<std::string>& names() const { return rec.names(); }

  void makeCurves();
  void makePaths();
  void makeAnimation(std::size_t frames);
  MapImage mapImage(double x0m, double y0m, double wm, double hm,
                    double max_px) const;
  void mapEntries(const MapImage& g, std::vector<fg::KeyEntry>& key) const;
  fg::KeyEntry robotEntry(std::size_t i, bool dashed_by_robot) const;
  fg::Area page(fg::Figure& f, double h, const std::vector<fg::KeyEntry>& key,
                const std::string& title) const;
  void trajectoryAxes(const fg::Area& area, fg::Axis& ax, fg::Axis& ay) const;
  fg::Panel errorPanel(int p, const fg::Area& area, double thr) const;
};

void RunFigures::Data::makeCurves() {
  const std::size_t n = series().size(), cols = look.columns();
  const double t0 = facts.t0, t1 = facts.t1;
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
  double lo = 1e300;
  for (std::size_t i : facts.followers)
    for (double v : series()[i].eerror.values())
      if (v > 0) lo = std::min(lo, v);
  err_floor = lo < 1e300 ? std::max(lo, 1e-6) : 1e-6;
  const double lowest = -1e300;
  for (auto* c : {&cv, &cw, &cxe, &cye, &ce, &cth, &ccv, &ccw}) c->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& s = series()[i];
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
}

void RunFigures::Data::makePaths() {
  // Paths thinned to a pixel of the view (the curves' resolution).
  const double eps =
      std::max(facts.x1 - facts.x0, facts.y1 - facts.y0) / look.w_px;
  path.resize(series().size());
  for (std::size_t i = 0; i < series().size(); ++i)
    for (std::size_t k : thinPath(series()[i].x, series()[i].y, eps)) {
      path[i].t.push_back(series()[i].x[k]);
      path[i].y.push_back(series()[i].y[k]);
    }
}

MapImage RunFigures::Data::mapImage(double x0m, double y0m, double wm,
                                    double hm, double max_px) const {
  MapImage g;
  if (!world || !(wm > 0) || !(hm > 0)) return g;
  const world::Box bounds = world->bounds();
  auto m = std::make_shared<fg::GreyMap>();
  const double px = std::max(world->resolution(), std::max(wm, hm) / max_px);
  m->w = std::max(1, static_cast<int>(std::ceil(wm / px)));
  m->h = std::max(1, static_cast<int>(std::ceil(hm / px)));
  m->px.resize(std::size_t(m->w) * std::size_t(m->h));
  for (int r = 0; r < m->h; ++r)
    for (int c = 0; c < m->w; ++c) {
      const double x = x0m + (c + 0.5) * wm / m->w,
                   y = y0m + (m->h - r - 0.5) * hm / m->h;
      std::uint8_t& v =
          m->px[std::size_t(r) * std::size_t(m->w) + std::size_t(c)];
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
  g.map = std::move(m);
  return g;
}

void RunFigures::Data::mapEntries(const MapImage& g,
                                  std::vector<fg::KeyEntry>& key) const {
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
}

fg::KeyEntry RunFigures::Data::robotEntry(std::size_t i,
                                          bool dashed_by_robot) const {
  fg::KeyEntry e;
  e.text = names()[i];
  e.stroke = {rgbOf(i), lw, dashed_by_robot ? dashOf(i) : fg::Dash::solid};
  e.marker = markerOf(i);
  e.marker_colour = rgbOf(i);
  e.marker_size = msize;
  return e;
}

/// The page of a figure of height factor h: its size, the plot area (px)
/// returned and, on screen, the title and the key right of the area;
/// paper: the key in rows above it.
fg::Area RunFigures::Data::page(fg::Figure& f, double h,
                                const std::vector<fg::KeyEntry>& key,
                                const std::string& title) const {
  const double W = look.w_px, H = std::round(look.h_px * h);
  const double line = 1.3 * look.font_pt / look.heightPt(h);
  double top = 1.0 - 2.2 * line;
  if (look.paper) {
    const auto rows = (key.size() + std::size_t(look.key_cols) - 1) /
                      std::size_t(look.key_cols);
    top = 1.0 - (double(rows) + 0.4) * line;
  }
  const fg::Area a{look.l * W, (1 - top) * H, look.r * W,
                   (1 - bottomOf(look, h)) * H};
  f.w = int(W);
  f.h = int(H);
  f.dpi = look.dpi;
  f.key = key;
  f.key_style = keystyle;
  if (look.paper) {
    fg::Canvas probe(fg::Format::pixels, 8, 8);
    const fg::Pt ks = fg::keySize(probe, key, keystyle);
    f.key_at = {0.5 * (W - ks.x), 0.005 * H};
  } else {
    f.texts.push_back({0.5 * (a.l + a.r), 0.5 * a.t, title, font, kBlack});
    f.key_at = {(look.r + 0.01) * W, a.t};
  }
  return a;
}

void RunFigures::Data::trajectoryAxes(const fg::Area& area, fg::Axis& ax,
                                      fg::Axis& ay) const {
  ax = {facts.x0, facts.x1, false, "x [m]"};
  ay = {facts.y0, facts.y1, false, "y [m]"};
  fg::niceRange(ax.lo, ax.hi, axstyle.x_ticks);
  fg::niceRange(ay.lo, ay.hi, axstyle.y_ticks);
  fg::equalScale(area, ax, ay);
}

RunFigures::RunFigures(const OutputParams& out, const PlotRecorder& rec,
                       const world::OccupancyWorld* world,
                       const PlotContext& ctx)
    : d_(std::make_unique<Data>(out, rec, world, ctx)) {}

RunFigures::~RunFigures() = default;

bool RunFigures::hasFollowers() const { return !d_->facts.followers.empty(); }

// Trajectories over the map's walls, equal axes, start (open circle) and
// end (triangle) markers.
fg::Figure RunFigures::trajectories() const {
  const Data& d = *d_;
  std::vector<fg::KeyEntry> key;
  for (std::size_t i = 0; i < d.names().size(); ++i)
    key.push_back(d.robotEntry(i, true));
  // The map's entries join the key; the paper preset's key rows change
  // the area, so the axes are made again for the final page.
  fg::Figure probe;
  fg::Axis ax, ay;
  const fg::Area first = d.page(probe, 1.0, key, "");
  d.trajectoryAxes(first, ax, ay);
  const MapImage map =
      d.mapImage(ax.lo, ay.lo, ax.hi - ax.lo, ay.hi - ay.lo, first.w());
  d.mapEntries(map, key);
  fg::Figure f;
  fg::Panel p;
  p.area = d.page(f, 1.0, key, "Trajectories (ground truth)");
  d.trajectoryAxes(p.area, p.x, p.y);
  p.style = d.axstyle;
  // The same view at the same width (the screen preset): the same map.
  const bool same = p.area.w() == first.w() && p.x.lo == ax.lo &&
                    p.x.hi == ax.hi && p.y.lo == ay.lo && p.y.hi == ay.hi;
  p.map = same ? map.map
               : d.mapImage(p.x.lo, p.y.lo, p.x.hi - p.x.lo, p.y.hi - p.y.lo,
                            p.area.w())
                     .map;
  const auto every = [](std::size_t n) {
    return std::max<std::size_t>(1, n / 6);
  };
  for (std::size_t i = 0; i < d.names().size(); ++i) {
    const Curve& c = d.path[i];
    p.series.push_back({c.t,
                        c.y,
                        {rgbOf(i), d.lw, dashOf(i)},
                        markerOf(i),
                        d.msize,
                        every(c.t.size()),
                        0});
    if (c.t.empty()) continue;
    p.marks.push_back({c.t.front(), c.y.front(), fg::Marker::circle_open,
                       1.8 * d.msize, rgbOf(i), d.lw});
    p.marks.push_back({c.t.back(), c.y.back(), fg::Marker::triangle,
                       1.8 * d.msize, rgbOf(i), d.lw});
  }
  f.panels.push_back(std::move(p));
  return f;
}

/// Panel p (0 x_e, 1 y_e, 2 |e| on a log scale with the settle threshold
/// and times, 3 theta_e) of the tracking errors.
fg::Panel RunFigures::Data::errorPanel(int p, const fg::Area& pa,
                                       double thr) const {
  const std::vector<Curve>* data[4] = {&cxe, &cye, &ce, &cth};
  const char* labels[4] = {"x_e [m]", "y_e [m]", "|e| [m]", "θ_e [rad]"};
  const std::size_t cols = look.columns();
  std::vector<const std::vector<double>*> ys;
  for (std::size_t i : facts.followers) ys.push_back(&(*data[p])[i].y);
  fg::Panel panel;
  panel.area = pa;
  panel.x = {facts.t0, facts.t1, false, p == 3 ? "t [s]" : "", p == 3};
  panel.y = {0, 1, p == 2, labels[p]};
  if (p == 2) {
    auto [lo, hi] = rangeOf(ys, true);
    if (thr > 0) hi = std::max(hi, thr);
    lo = std::max(std::min(lo, err_floor) * 0.8, 1e-12);
    hi = std::max(hi, lo * 10);
    panel.y.lo = std::pow(10.0, std::floor(std::log10(lo)));
    panel.y.hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else {
    auto [lo, hi] = rangeOf(ys);
    fg::niceRange(lo, hi, 4);
    panel.y.lo = lo;
    panel.y.hi = hi;
  }
  panel.style = axstyle;
  panel.style.y_ticks = 4;
  panel.style.top_label = p == 0;
  for (std::size_t i : facts.followers) {
    const Curve& cu = (*data[p])[i];
    panel.series.push_back({cu.t,
                            cu.y,
                            {rgbOf(i), lw, dashOf(i)},
                            markerOf(i),
                            msize,
                            cols / 6 + 1,
                            i * cols / 24});
  }
  if (p != 2) return panel;
  for (std::size_t i : facts.followers)
    if (const auto* r = facts.result(i); r && r->settle_time_s) {
      panel.rules.push_back(
          {true, *r->settle_time_s, {rgbOf(i), 0.7 * lw, dashOf(i)}});
      panel.marks.push_back(
          {*r->settle_time_s, thr, markerOf(i), 1.5 * msize, rgbOf(i), lw});
    }
  if (thr > 0) {
    panel.rules.push_back({false, thr, {kGrey40, lw, fg::Dash::dotted}});
    char b[64];
    std::snprintf(b, sizeof b, "settle threshold %.3g m", thr);
    fg::Note n;
    n.y = thr;
    n.dx = -0.5 * font;
    n.dy = -0.3 * font;
    n.text = b;
    n.size = font;
    n.colour = kGrey40;
    n.h = fg::HAlign::right;
    n.v = fg::VAlign::bottom;
    panel.notes.push_back(n);
  }
  return panel;
}

// Tracking errors: four panels sharing one plot area's left and right.
fg::Figure RunFigures::trackingErrors() const {
  const Data& d = *d_;
  const double h = d.look.paper ? 1.9 : 1.45;
  std::vector<fg::KeyEntry> key;
  for (std::size_t i : d.facts.followers) key.push_back(d.robotEntry(i, true));
  {
    // The settle times: upright lines in each follower's colour and
    // dashes (the threshold, dotted, is labelled where it is drawn).
    fg::KeyEntry e;
    e.text = "settle time";
    e.vertical = true;
    e.stroke = {kGrey40, d.lw, fg::Dash::dashed};
    key.push_back(e);
  }
  double thr = -1;
  for (std::size_t i : d.facts.followers)
    if (const auto* r = d.facts.result(i)) thr = r->settle_threshold_m;
  fg::Figure f;
  const fg::Area area =
      d.page(f, h, key, "Tracking errors (ground truth, follower frame)");
  const double gap = 0.012 * f.h, ph = area.h() / 4.0;
  for (int p = 0; p < 4; ++p) {
    const fg::Area pa{area.l, area.t + p * ph, area.r,
                      area.t + (p + 1) * ph - (p < 3 ? gap : 0)};
    f.panels.push_back(d.errorPanel(p, pa, thr));
  }
  return f;
}

// Velocities: measured (solid, points), commanded (dashed), limits.
fg::Figure RunFigures::velocity(bool angular) const {
  const Data& d = *d_;
  const double lim = angular ? d.facts.max_w : d.facts.max_v;
  std::vector<fg::KeyEntry> key;
  for (std::size_t i = 0; i < d.names().size(); ++i)
    key.push_back(d.robotEntry(i, false));
  fg::KeyEntry e;
  e.text = "measured";
  e.stroke = {kBlack, d.lw, fg::Dash::solid};
  key.push_back(e);
  e.text = "commanded";
  e.stroke.dash = fg::Dash::dashed;
  key.push_back(e);
  char b[64];
  std::snprintf(b, sizeof b, "limit ±%g %s", lim, angular ? "rad/s" : "m/s");
  e.text = b;
  e.stroke = {kGrey70, d.lw, fg::Dash::dotted};
  key.push_back(e);
  fg::Figure f;
  fg::Panel p;
  p.area =
      d.page(f, 1.0, key, angular ? "Angular velocity" : "Linear velocity");
  const std::vector<Curve>& meas = angular ? d.cw : d.cv;
  const std::vector<Curve>& cmd = angular ? d.ccw : d.ccv;
  std::vector<const std::vector<double>*> ys;
  for (std::size_t i = 0; i < d.names().size(); ++i) {
    ys.push_back(&meas[i].y);
    ys.push_back(&cmd[i].y);
  }
  auto [lo, hi] = rangeOf(ys);
  lo = std::min(lo, -lim);
  hi = std::max(hi, lim);
  fg::niceRange(lo, hi, d.axstyle.y_ticks);
  p.x = {d.facts.t0, d.facts.t1, false, "t [s]"};
  p.y = {lo, hi, false, angular ? "ω [rad/s]" : "v [m/s]"};
  p.style = d.axstyle;
  const std::size_t cols = d.look.columns();
  for (std::size_t i = 0; i < d.names().size(); ++i) {
    p.series.push_back({meas[i].t,
                        meas[i].y,
                        {rgbOf(i), d.lw, fg::Dash::solid},
                        markerOf(i),
                        d.msize,
                        cols / 6 + 1,
                        i * cols / 24});
    if (!d.series()[i].error.empty())
      p.series.push_back(
          {cmd[i].t, cmd[i].y, {rgbOf(i), d.lw, fg::Dash::dashed}});
  }
  p.rules.push_back({false, lim, {kGrey70, d.lw, fg::Dash::dotted}});
  p.rules.push_back({false, -lim, {kGrey70, d.lw, fg::Dash::dotted}});
  f.panels.push_back(std::move(p));
  return f;
}

// Overview: the map (walls black, unknown grey) around the run (or all of
// it), every trajectory, start (circle) and end pose (footprint to scale,
// arrow along the heading).
fg::Figure RunFigures::overview() const {
  const Data& d = *d_;
  const RunFacts& fa = d.facts;
  const double font = d.font, lw = d.lw, ov_w = d.look.w_px;
  const double w_m = fa.w_m, h_m = fa.h_m;
  std::vector<fg::KeyEntry> key;
  for (std::size_t i = 0; i < d.names().size(); ++i) {
    if (d.series()[i].t.empty()) continue;
    fg::KeyEntry e;
    e.text = d.names()[i];
    e.stroke = {rgbOf(i), 2 * lw / d.look.lw, dashOf(i)};
    key.push_back(e);
  }
  {
    fg::KeyEntry e;
    e.text = "start";
    e.line = false;
    e.marker = fg::Marker::circle_open;
    e.marker_size = 1.8 * d.msize;
    e.stroke.width = lw;
    key.push_back(e);
    e = {};
    e.text = "end (footprint, heading)";
    e.circle = true;
    e.stroke = {kBlack, lw, fg::Dash::solid};
    key.push_back(e);
  }
  // Room: left for the y tics and label, below for the x ones (and the
  // key), above for the title; the page takes the view's proportions.
  const double left = 5.5 * font, right = 1.5 * font;
  const double top = d.look.paper ? 1.0 * font : 2.6 * font;
  const MapImage map =
      d.mapImage(fa.vx0, fa.vy0, w_m, h_m, ov_w - left - right);
  d.mapEntries(map, key);  // only what the view shows
  const auto heightFor = [&](double bottom) {
    return std::clamp(
        std::round((ov_w - left - right) * h_m / w_m + top + bottom),
        0.25 * ov_w, 1.6 * ov_w);
  };
  const auto areaFor = [&](double h, double bottom) {
    return fitArea({left, top, ov_w - right, h - bottom}, w_m, h_m);
  };
  // The key inside the map's top left corner if it fits there (and the
  // map is not a wide strip), else below it in as many columns as the
  // page's width takes: never cut by the page's edge.
  fg::KeyStyle ks = d.keystyle;
  ks.boxed = true;
  ks.columns = 1;
  fg::Canvas probe(fg::Format::pixels, 8, 8, d.look.dpi);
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
  fg::Figure f;
  f.w = int(ov_w);
  f.h = int(ov_h);
  f.dpi = d.look.dpi;
  fg::Panel p;
  p.area = area;
  p.x = {fa.vx0, fa.vx0 + w_m, false, "x [m]"};
  p.y = {fa.vy0, fa.vy0 + h_m, false, "y [m]"};
  p.style = d.axstyle;
  p.map = map.map;
  for (std::size_t i = 0; i < d.names().size(); ++i) {
    const auto& sr = d.series()[i];
    if (sr.t.empty()) continue;
    const fg::Stroke thick{rgbOf(i), 2 * lw / d.look.lw, dashOf(i)};
    p.series.push_back({d.path[i].t, d.path[i].y, thick});
    p.marks.push_back({sr.x.front(), sr.y.front(), fg::Marker::circle_open,
                       1.8 * d.msize, rgbOf(i), lw});
    const double th = sr.theta.back(), r = fa.radius;
    p.circles.push_back({sr.x.back() + fa.chassis_x * std::cos(th),
                         sr.y.back() + fa.chassis_x * std::sin(th),
                         r,
                         {rgbOf(i), lw, fg::Dash::solid}});
    p.arrows.push_back({sr.x.back(),
                        sr.y.back(),
                        sr.x.back() + 2.5 * r * std::cos(th),
                        sr.y.back() + 2.5 * r * std::sin(th),
                        {rgbOf(i), thick.width, fg::Dash::solid},
                        0.8 * font});
  }
  f.panels.push_back(std::move(p));
  if (!d.look.paper)
    f.texts.push_back({0.5 * (area.l + area.r), 0.5 * area.t,
                       "The run (ground truth)", font, kBlack});
  f.key = key;
  f.key_style = ks;
  if (key_below) {
    const fg::Pt s = fg::keySize(probe, key, ks);
    f.key_at = {std::max(0.0, 0.5 * (ov_w - s.x)), ov_h - s.y - 0.4 * font};
  } else {
    f.key_at = {area.l + 0.5 * font, area.t + 0.5 * font};
  }
  return f;
}

// The formation moving: full frames (640 x 480, frame 0 at t = 0):
// footprints to scale with headings, slots (x), links from each leader to
// its followers, trails.
void RunFigures::Data::makeAnimation(std::size_t nframes) {
  const double gf = kGifFont;
  frames = nframes;
  samples = series()[0].t.size();
  const std::size_t m = std::min(samples, 8 * frames + 1);
  at.resize(m);
  for (std::size_t j = 0; j < m; ++j) at[j] = (samples - 1) * j / (m - 1);
  frame_j.resize(frames + 1);
  for (std::size_t f = 0; f <= frames; ++f) {
    const std::size_t k = (samples - 1) * f / frames;
    std::size_t j = 0;
    while (j + 1 < m && at[j + 1] <= k) ++j;
    frame_j[f] = j;
  }
  for (std::size_t i = 0; i < names().size(); ++i) {
    fg::KeyEntry e;
    e.text = names()[i];
    e.stroke = {rgbOf(i), 1.5, fg::Dash::solid};
    e.marker = fg::Marker::circle;
    e.marker_colour = rgbOf(i);
    e.marker_size = 8;
    gif_key.push_back(e);
  }
  fg::KeyEntry e;
  e.text = "slot";
  e.line = false;
  e.marker = fg::Marker::cross;
  e.marker_size = 9;
  e.stroke.width = 2;
  gif_key.push_back(e);
  e = {};
  e.text = "link";
  e.stroke = {kGrey90, 1.5, fg::Dash::solid};
  gif_key.push_back(e);
  e = {};
  char b[64];
  std::snprintf(b, sizeof b, "r = %.3g m", facts.radius);
  e.text = b;
  e.circle = true;
  e.stroke = {kBlack, 2, fg::Dash::solid};
  gif_key.push_back(e);
  if (pp.animation_scans) {
    e = {};
    e.text = "scan";
    e.line = false;
    e.marker = fg::Marker::circle;
    e.marker_colour = kScan;
    e.marker_size = 4;
    gif_key.push_back(e);
  }
  gif_ks.font = gf;
  gif_ks.sample = 1.6 * gf;
  fg::Canvas probe(fg::Format::pixels, 8, 8);
  const fg::Pt kz = fg::keySize(probe, gif_key, gif_ks);
  // The frames' plot area, and the view (m) it shows in each frame.
  const fg::Area box{4.8 * gf, 2.2 * gf, kFrameW - kz.x - 1.2 * gf,
                     kFrameH - 3.4 * gf};
  views = animationViews(series(), at, frames, box, pp, facts.vx0, facts.vy0,
                         facts.w_m, facts.h_m);
  if (!views.moving)
    fixed_map = mapImage(views.x0[0], views.y0[0], views.w_m, views.h_m,
                         views.area.w());
}

std::size_t RunFigures::frames() const {
  return d_->samples > 1 ? d_->frames : 0;
}

const AnimationViews& RunFigures::views() const { return d_->views; }

std::vector<fg::Rgb> RunFigures::palette() const {
  // The figure's own colours, exact.
  std::vector<fg::Rgb> palette{{1, 1, 1}, kBlack};
  for (std::size_t i = 0; i < d_->names().size() && i < 11; ++i)
    palette.push_back(rgbOf(i));
  for (const char* h : {"#909090", "#d9d9d9", "#cdcdcd", "#1f9e89"})
    palette.push_back(fg::Rgb::hex(h));
  return palette;
}

fg::Figure RunFigures::frame(std::size_t f) const {
  const Data& d = *d_;
  const auto& series = d.series();
  const double gf = Data::kGifFont;
  const std::size_t k = (d.samples - 1) * f / d.frames;
  const AnimationViews& v = d.views;
  fg::Figure fig;
  fig.w = kFrameW;
  fig.h = kFrameH;
  fg::Panel p;
  p.area = v.area;
  p.x = {v.x0[f], v.x0[f] + v.w_m, false, "x [m]"};
  p.y = {v.y0[f], v.y0[f] + v.h_m, false, "y [m]"};
  p.style = {gf, 1.0, 6, 5};
  p.map = v.moving ? d.mapImage(v.x0[f], v.y0[f], v.w_m, v.h_m, v.area.w()).map
                   : d.fixed_map.map;
  // Trails: each robot's samples up to this frame.
  for (std::size_t i = 0; i < series.size(); ++i) {
    fg::Series s;
    for (std::size_t q = 0; q <= d.frame_j[f]; ++q) {
      s.x.push_back(series[i].x[d.at[q]]);
      s.y.push_back(series[i].y[d.at[q]]);
    }
    s.stroke = {rgbOf(i), 1, fg::Dash::solid};
    if (s.x.size() > 1) p.series.push_back(std::move(s));
  }
  const double r = d.facts.radius, cx = d.facts.chassis_x;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    const double th = s.theta[k];
    if (i > 0 && s.slot_x.size() > k && s.leader >= 0) {
      const auto& l = series[static_cast<std::size_t>(s.leader)];
      p.segments.push_back(
          {l.x[k], l.y[k], s.x[k], s.y[k], {kGrey90, 1.5, fg::Dash::solid}});
      p.marks.push_back(
          {s.slot_x[k], s.slot_y[k], fg::Marker::cross, 9, rgbOf(i), 2});
    }
    p.circles.push_back({s.x[k] + cx * std::cos(th),
                         s.y[k] + cx * std::sin(th),
                         r,
                         {rgbOf(i), 2, fg::Dash::solid}});
    p.arrows.push_back({s.x[k],
                        s.y[k],
                        s.x[k] + 4 * r * std::cos(th),
                        s.y[k] + 4 * r * std::sin(th),
                        {rgbOf(i), 2, fg::Dash::solid},
                        8});
  }
  if (d.pp.animation_scans && k < d.rec.scans().size())
    for (const Point2& q : d.rec.scans()[k])
      p.marks.push_back({q.x, q.y, fg::Marker::circle, 3, kScan, 1});
  fig.panels.push_back(std::move(p));
  char b[64];
  std::snprintf(b, sizeof b, "t = %.1f s", series[0].t[k]);
  fig.texts.push_back(
      {0.5 * (v.area.l + v.area.r), 0.5 * v.area.t, b, gf, kBlack});
  fig.key = d.gif_key;
  fig.key_style = d.gif_ks;
  fig.key_at = {v.area.r + 0.8 * gf, v.area.t};
  return fig;
}

}  // namespace formsim::io::detail
