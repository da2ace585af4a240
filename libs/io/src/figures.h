// formsim io (private): the run's figures described once from the plot
// recorder (figure::Figure: axes, series, styles, marks, notes, key), for
// libs/figure to draw on any page. plots.cpp writes them.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "formsim/figure/figure.h"
#include "formsim/io/output.h"
#include "formsim/io/plots.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io::detail {

/// The preset's sizes. PNGs are rendered at `dpi`; the PDF and SVG have
/// the same size in inches.
struct Look {
  bool paper = false;
  double w_px = 1000, h_px = 750;  // a figure of height factor 1, at dpi
  double dpi = 96, font_pt = 12, lw = 1.5;
  double l = 0.11, r = 0.80;  // every time plot's area, screen fractions
  int key_cols = 1;           // paper: key above the plot, in columns
  std::size_t columns() const;
  double heightPt(double h) const { return h_px * h * 72.0 / dpi; }
};

/// The preset's look for keys whose longest title has `chars` characters.
Look lookFor(const OutputParams& out, std::size_t chars);

/// formation.gif's view in each frame: the plot area, the view's size (m)
/// and each frame's lower left corner (see PlotParams::animation_view).
struct AnimationViews {
  figure::Area area;
  double w_m = 1, h_m = 1;
  std::vector<double> x0, y0;  // per frame
  bool moving = false;
};

/// The run's figures. Built once (curves decimated to the page's columns,
/// paths thinned to its pixels); each figure's description is made on
/// demand, so that several threads can make and draw them at once.
class RunFigures {
 public:
  RunFigures(const OutputParams& out, const PlotRecorder& rec,
             const world::OccupancyWorld* world, const PlotContext& ctx);
  ~RunFigures();
  RunFigures(const RunFigures&) = delete;
  RunFigures& operator=(const RunFigures&) = delete;

  figure::Figure trajectories() const;
  bool hasFollowers() const;
  figure::Figure trackingErrors() const;
  figure::Figure velocity(bool angular) const;
  figure::Figure overview() const;

  /// formation.gif's frames, px.
  static constexpr int kFrameW = 640, kFrameH = 480;
  /// formation.gif: frames() + 1 frames (none if the run has too few
  /// samples or the animation is off), their palette and each frame.
  std::size_t frames() const;
  std::vector<figure::Rgb> palette() const;
  figure::Figure frame(std::size_t f) const;
  const AnimationViews& views() const;

 private:
  struct Data;
  std::unique_ptr<Data> d_;
};

}  // namespace formsim::io::detail
