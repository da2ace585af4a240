// formsim figure: axes (linear or log, ticks at 1, 2, 5 x 10^k, grid,
// labels) and keys drawn on a Canvas.
#pragma once

#include <string>
#include <vector>

#include "formsim/figure/canvas.h"

namespace formsim::figure {

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::string label;  ///< rich text (canvas.h)
  bool tick_labels = true;
};

/// A plot area in page pixels.
struct Area {
  double l = 0, t = 0, r = 1, b = 1;
  double w() const { return r - l; }
  double h() const { return b - t; }
};

/// About `n` ticks over [lo, hi] at 1, 2 or 5 x 10^k; `step` set.
std::vector<double> niceTicks(double lo, double hi, int n, double* step);
/// [lo, hi] widened to whole tick steps (as gnuplot's autoscale does); a
/// range of zero width grows about its value first.
void niceRange(double& lo, double& hi, int n);
/// Grows the x or the y range about its centre so that one unit is as
/// many pixels along x as along y in `a` (a map's proportions).
void equalScale(const Area& a, Axis& x, Axis& y);

struct AxesStyle {
  double font = 16;              ///< px
  double lw = 1.5;               ///< the frame's line width, px
  int x_ticks = 8, y_ticks = 6;  ///< about this many
  /// false: no label on a y tick at the area's top edge (a panel stacked
  /// under another, whose bottom label would be there).
  bool top_label = true;
};

class Axes {
 public:
  Axes(Canvas& c, const Area& a, const Axis& x, const Axis& y,
       const AxesStyle& s);
  double X(double x) const;
  double Y(double y) const;
  Pt at(double x, double y) const { return {X(x), Y(y)}; }
  /// Grid, frame, ticks, tick labels and axis labels.
  void draw();
  /// The frame and ticks again, over what was drawn since draw().
  void border();
  /// y(x) as a line (NaN: a gap), clipped to the area; with `every` > 0 a
  /// marker of `size` px on every every-th point from `first`.
  void curve(const std::vector<double>& x, const std::vector<double>& y,
             const Stroke& s, Marker m = Marker::none, std::size_t every = 0,
             double size = 0, std::size_t first = 0);
  void hline(double y, const Stroke& s);
  void vline(double x, const Stroke& s);
  void clip();
  void unclip();
  const Area& area() const { return a_; }
  const Axis& xAxis() const { return x_; }
  const Axis& yAxis() const { return y_; }

 private:
  struct Tick {
    double v;
    bool major;
    std::string label;
  };
  static std::vector<Tick> ticks(const Axis& ax, int n);
  int xTicks() const;
  int yTicks() const;
  Canvas& c_;
  Area a_;
  Axis x_, y_;
  AxesStyle s_;
};

/// One line of a key: a sample (a line, a marker, a circle or a filled
/// box) and its text.
struct KeyEntry {
  std::string text;
  bool line = true;
  Stroke stroke;
  Marker marker = Marker::none;
  Rgb marker_colour;
  double marker_size = 8;
  bool circle = false;    ///< an open circle (a footprint)
  bool vertical = false;  ///< the line upright (a time marker)
  bool box = false;       ///< a filled box of `fill`
  Rgb fill;
};

struct KeyStyle {
  double font = 16;    ///< px
  double sample = 40;  ///< px, the sample's width
  int columns = 1;
  bool boxed = true;  ///< a frame, white behind
};

/// The key's size in px.
Pt keySize(Canvas& c, const std::vector<KeyEntry>& e, const KeyStyle& s);
/// The most columns, up to `s.columns`, at which the key is at most
/// `max_w` px wide; 1 if even one column is wider (the caller then puts it
/// elsewhere or lets its text run over).
int fitKeyColumns(Canvas& c, const std::vector<KeyEntry>& e, KeyStyle s,
                  double max_w);
/// The key with its top left corner at (x, y).
void drawKey(Canvas& c, double x, double y, const std::vector<KeyEntry>& e,
             const KeyStyle& s);

}  // namespace formsim::figure
