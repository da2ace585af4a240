#include "formsim/io/plots.h"

#include <mrpt/img/CImage.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/process.h"
#include "formsim/io/output.h"
#include "formsim/world/world.h"
#include "palette.h"
#include "png.h"

namespace fs = std::filesystem;

namespace formsim::io {

// ----------------------------------------------------------- PlotRecorder --

PlotRecorder::PlotRecorder(const sim::Scenario& sc,
                           std::vector<std::string> robot_names,
                           std::size_t max_points)
    : names_(std::move(robot_names)), series_(names_.size()) {
  const double ticks = sc.scenario.duration_s * sc.scenario.control_rate_hz;
  stride_ = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ticks / double(max_points))));
}

void PlotRecorder::onTick(const sim::TickView& tick) {
  if (k_++ % stride_ != 0) return;
  for (std::size_t i = 0; i < series_.size(); ++i) {
    Series& s = series_[i];
    const Pose2& p = (*tick.poses)[i];
    const Twist2& u = (*tick.twists)[i];
    s.t.push_back(tick.t_s);
    s.x.push_back(p.x);
    s.y.push_back(p.y);
    s.v.push_back(u.v);
    s.w.push_back(u.w);
  }
  for (const auto& f : *tick.followers) {
    Series& s = series_[f.robot.index];
    s.x_e.push_back(f.x_e_m);
    s.y_e.push_back(f.y_e_m);
    s.error.push_back(f.error_m);
    s.theta_e.push_back(f.theta_e_rad);
  }
}

namespace {

/// True if `p` is a complete PNG (ends with its IEND chunk) or GIF (ends
/// with its trailer byte): what gnuplot writes on a full disk is cut short
/// although it exits 0.
bool completeImage(const fs::path& p) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec || size < 12) return false;
  std::ifstream f(p, std::ios::binary);
  char tail[12];
  f.seekg(-12, std::ios::end);
  if (!f.read(tail, sizeof tail)) return false;
  if (p.extension() == ".gif") return tail[11] == 0x3b;
  static const char iend[12] = {0,   0,   0,      0,      'I',    'E',
                                'N', 'D', '\xae', '\x42', '\x60', '\x82'};
  return std::equal(tail, tail + 12, iend);
}

/// Why nothing more can be written in `dir`, as an errno (0: up to 4 MiB
/// could be written): tells a full disk from gnuplot's own failures.
int probeWrite(const fs::path& dir) {
  const std::string probe = (dir / "probe").string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return errno;
  static const std::string block(64 * 1024, '\0');
  int e = 0;
  for (int i = 0; i < 64 && e == 0; ++i)
    if (::write(fd, block.data(), block.size()) < 0) e = errno;
  if (e == 0 && ::fsync(fd) != 0 && errno != EINVAL) e = errno;
  ::close(fd);
  ::unlink(probe.c_str());
  return e;
}

/// Removes the plots' temporary directory on every way out.
struct Staging {
  fs::path dir;
  ~Staging() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world) {
  // gnuplot and formsim write into plots.part/; each file is renamed into
  // out_dir once complete.
  const fs::path dir(out_dir);
  const Staging stage{dir / kPlotsStagingDir};
  removeOutput(stage.dir.string());
  {
    std::error_code ec;
    fs::create_directory(stage.dir, ec);
    if (ec) throw OutputError(stage.dir.string(), ec.message());
  }
  const auto colour = detail::robotColourHex;
  const auto& names = rec.names();
  const auto& series = rec.series();
  std::ostringstream gp;
  gp << "# formsim plots; run: gnuplot plots.gp (in this directory)\n";
  char buf[512];
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& s = series[i];
    gp << "$r" << i << " << EOD\n";
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%.4f %.6g %.6g %.6g %.6g", s.t[k], s.x[k],
                    s.y[k], s.v[k], s.w[k]);
      gp << buf;
      if (i > 0 && k < s.error.size()) {
        std::snprintf(buf, sizeof buf, " %.6g %.6g %.6g %.6g", s.x_e[k],
                      s.y_e[k], s.error[k], s.theta_e[k]);
        gp << buf;
      }
      gp << "\n";
    }
    gp << "EOD\n";
  }
  gp << "set terminal pngcairo size " << out.plot_width_px << ","
     << out.plot_height_px << " enhanced font 'Sans,11' linewidth 1.5\n"
     << "set grid\nset key outside right top box\n";

  const auto plotAll = [&](std::size_t first, const std::string& cols,
                           const std::string& style) {
    gp << "plot ";
    for (std::size_t i = first; i < names.size(); ++i) {
      gp << (i > first ? ", \\\n     " : "") << "$r" << i << " using " << cols
         << " with " << style << " lc rgb '" << colour(i) << "' title "
         << gnuplotQuote(names[i]);
    }
    gp << "\n";
  };

  // 1. Trajectories, with start (circle) and end (triangle) markers.
  gp << "set output 'trajectories.png'\n"
        "set title 'Trajectories (ground truth)'\n"
        "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset size ratio -1\n"
        "plot ";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& s = series[i];
    if (i) gp << ", \\\n     ";
    gp << "$r" << i << " using 2:3 with lines lw 2 lc rgb '" << colour(i)
       << "' title " << gnuplotQuote(names[i]);
    if (!s.t.empty()) {
      std::snprintf(buf, sizeof buf,
                    ", '+' using (%.6g):(%.6g) every ::0::0 with points pt 6 "
                    "ps 1.5 lc rgb '%s' notitle, '+' using (%.6g):(%.6g) "
                    "every ::0::0 with points pt 9 ps 1.5 lc rgb '%s' notitle",
                    s.x.front(), s.y.front(), colour(i), s.x.back(), s.y.back(),
                    colour(i));
      gp << buf;
    }
  }
  gp << "\nset size noratio\n";

  // 2. Tracking errors: x_e, y_e, |e| and the heading error per follower.
  gp << "set output 'tracking_errors.png'\n"
        "set multiplot layout 4,1 title 'Tracking errors (ground truth, "
        "follower frame)'\n"
        "set xlabel ''\nset title ''\nset autoscale xfix\n"
        "set ylabel 'x_e [m]'\n";
  plotAll(1, "1:6", "lines");
  gp << "set ylabel 'y_e [m]'\n";
  plotAll(1, "1:7", "lines");
  gp << "set ylabel '|e| [m]'\n";
  plotAll(1, "1:8", "lines");
  gp << "set ylabel '{/Symbol q}_e [rad]'\nset xlabel 't [s]'\n";
  plotAll(1, "1:9", "lines");
  gp << "unset multiplot\n";

  // 3-4. Velocities of every robot.
  gp << "set autoscale xfix\n";
  gp << "set output 'linear_velocity.png'\nset title 'Linear velocity'\n"
        "set xlabel 't [s]'\nset ylabel 'v [m/s]'\n";
  plotAll(0, "1:4", "lines");
  gp << "set output 'angular_velocity.png'\nset title 'Angular velocity'\n"
        "set xlabel 't [s]'\nset ylabel '{/Symbol w} [rad/s]'\n";
  plotAll(0, "1:5", "lines");
  // 5. Overview: the world map, every trajectory, start (circle) and end
  // (arrow along the final heading).
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& sr : series)
    for (std::size_t k = 0; k < sr.x.size(); ++k) {
      x0 = std::min(x0, sr.x[k]);
      x1 = std::max(x1, sr.x[k]);
      y0 = std::min(y0, sr.y[k]);
      y1 = std::max(y1, sr.y[k]);
    }
  const double margin = 1.0;
  std::string map_layer;
  if (world) {
    // Show the map around the run, or all of it if it is small.
    const world::Box b = world->bounds();
    if ((b.x_max - b.x_min) * (b.y_max - b.y_min) < 2500.0) {
      x0 = std::min(x0 + margin, b.x_min);
      x1 = std::max(x1 - margin, b.x_max);
      y0 = std::min(y0 + margin, b.y_min);
      y1 = std::max(y1 - margin, b.y_max);
    }
    // The map image covers just that view, at most 400 pixels wide: gnuplot
    // draws the whole image in every frame of the animation.
    const double vx0 = x0 - margin, vy0 = y0 - margin;
    const double w_m = x1 - x0 + 2 * margin, h_m = y1 - y0 + 2 * margin;
    const double px = std::max(world->resolution(), std::max(w_m, h_m) / 400.0);
    const auto w = static_cast<unsigned>(std::ceil(w_m / px));
    const auto h = static_cast<unsigned>(std::ceil(h_m / px));
    mrpt::img::CImage img(w, h, mrpt::img::CH_GRAY);
    for (unsigned r = 0; r < h; ++r)  // row 0 is the top (largest y)
      for (unsigned c = 0; c < w; ++c) {
        const double x = vx0 + (c + 0.5) * px, y = vy0 + (h - r - 0.5) * px;
        *img(c, r) = world->occupied(x, y) ? 0 : 250;
      }
    writeFileAtomic((stage.dir / "world_map.png").string(),
                    detail::encodePng(img));
    std::snprintf(buf, sizeof buf,
                  "'world_map.png' binary filetype=png origin=(%.9g,%.9g) "
                  "dx=%.9g dy=%.9g with rgbimage notitle, ",
                  vx0, vy0, px, px);
    map_layer = buf;
  }
  std::snprintf(buf, sizeof buf,
                "set xrange [%.6g:%.6g]\nset yrange [%.6g:%.6g]\n", x0 - margin,
                x1 + margin, y0 - margin, y1 + margin);
  const std::string ranges = buf;
  gp << "set output 'overview.png'\nset title 'The run (ground truth)'\n"
        "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset size ratio -1\n"
     << ranges << "plot " << map_layer;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& sr = series[i];
    if (sr.t.empty()) continue;
    if (i) gp << ", \\\n     ";
    const double th =
        std::atan2(sr.y.size() > 1 ? sr.y.back() - sr.y[sr.y.size() - 2] : 0.0,
                   sr.x.size() > 1 ? sr.x.back() - sr.x[sr.x.size() - 2] : 1.0);
    std::snprintf(
        buf, sizeof buf,
        "$r%zu using 2:3 with lines lw 2 lc rgb '%s' title %s, "
        "'+' using (%.6g):(%.6g) every ::0::0 with points pt 6 ps 1.5 "
        "lc rgb '%s' notitle, '+' using (%.6g):(%.6g):(%.6g):(%.6g) "
        "every ::0::0 with vectors head filled lw 2 lc rgb '%s' "
        "notitle",
        i, colour(i), gnuplotQuote(names[i]).c_str(), sr.x.front(),
        sr.y.front(), colour(i), sr.x.back(), sr.y.back(), 0.3 * std::cos(th),
        0.3 * std::sin(th), colour(i));
    gp << buf;
  }
  gp << "\nset size noratio\nset autoscale\n";

  std::vector<std::string> images{"trajectories.png", "tracking_errors.png",
                                  "linear_velocity.png", "angular_velocity.png",
                                  "overview.png"};
  // 6. The formation moving, as an animated GIF (small: 640 x 480).
  if (out.animation && !series.empty() && series[0].t.size() > 1) {
    images.push_back("formation.gif");
    const std::size_t n = series[0].t.size();
    const auto frames = static_cast<std::size_t>(out.animation_frames);
    gp << "set terminal gif animate delay 8 size 640,480 optimize\n"
          "set output 'formation.gif'\nset size ratio -1\nset key off\n"
          "set xlabel 'x [m]'\nset ylabel 'y [m]'\n"
       << ranges;
    // Walls as filled rectangles (the world's merged boxes in view) rather
    // than the map image: gnuplot redraws an image in every frame, which
    // made the GIF cost 3-4 s of a 300 s office run. Maps with more boxes
    // in view than kMaxRects keep the image.
    std::string frame_map = map_layer;
    if (world) {
      std::vector<world::Box> in_view;
      for (const world::Box& b : world->wallBoxes())
        if (b.x_max >= x0 - margin && b.x_min <= x1 + margin &&
            b.y_max >= y0 - margin && b.y_min <= y1 + margin)
          in_view.push_back(b);
      constexpr std::size_t kMaxRects = 3000;
      if (in_view.size() <= kMaxRects) {
        for (std::size_t i = 0; i < in_view.size(); ++i) {
          const world::Box& b = in_view[i];
          std::snprintf(buf, sizeof buf,
                        "set object %zu rect from %.6g,%.6g to %.6g,%.6g "
                        "fc rgb 'black' fs solid noborder behind\n",
                        i + 1, b.x_min, b.y_min, b.x_max, b.y_max);
          gp << buf;
        }
        frame_map.clear();
      }
    }
    for (std::size_t f = 1; f <= frames; ++f) {
      const std::size_t k = (n - 1) * f / frames;
      std::snprintf(buf, sizeof buf, "set title 't = %.1f s'\nplot %s",
                    series[0].t[k], frame_map.c_str());
      gp << buf;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (i) gp << ", ";
        std::snprintf(buf, sizeof buf,
                      "$r%zu every ::0::%zu using 2:3 with lines lw 1 lc rgb "
                      "'%s', $r%zu every ::%zu::%zu using 2:3 with points pt 7 "
                      "ps 1.5 lc rgb '%s'",
                      i, k, colour(i), i, k, k, colour(i));
        gp << buf;
      }
      gp << "\n";
    }
  }
  gp << "unset output\n";

  writeFileAtomic((stage.dir / "plots.gp").string(), gp.str());
  const ProcessResult rc =
      runProcess({"gnuplot", "plots.gp"}, stage.dir.string());
  // The first image gnuplot did not make complete, if any.
  std::string bad;
  for (const auto& im : images)
    if (!completeImage(stage.dir / im)) {
      bad = im;
      break;
    }
  if (rc.started && !bad.empty())
    if (const int e = probeWrite(stage.dir))
      throwOutputError((dir / bad).string(), e);
  // The script and its map go into place in any case: gnuplot plots.gp in
  // out_dir makes the plots again.
  commitFile((stage.dir / "plots.gp").string(), (dir / "plots.gp").string());
  if (world)
    commitFile((stage.dir / "world_map.png").string(),
               (dir / "world_map.png").string());
  if (!rc.ok() || !bad.empty()) {
    std::cerr << "formsim: warning: gnuplot ";
    if (rc.ok())
      std::cerr << "made no complete " << bad;
    else
      std::cerr << rc.describe();
    std::cerr << "; plots not made";
    if (!rc.started)
      std::cerr << " (install gnuplot-nox, then run gnuplot plots.gp in "
                << out_dir << ")";
    std::cerr << "\n";
    if (!rc.output.empty()) std::cerr << rc.output;
    return false;
  }
  for (const auto& im : images)
    commitFile((stage.dir / im).string(), (dir / im).string());
  return true;
}

}  // namespace formsim::io
