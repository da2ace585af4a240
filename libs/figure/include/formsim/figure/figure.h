// formsim figure: a figure described once (its panels' axes, series,
// marks, rules, footprints, notes and map; its texts and key) and drawn on
// any page (PNG, PDF, SVG, a GIF frame's pixels) by draw().
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "formsim/figure/axes.h"
#include "formsim/figure/canvas.h"

namespace formsim::figure {

/// y(x) as a line (NaN: a gap), with a marker on every `every`-th point
/// from `first` if `marker` is set.
struct Series {
  std::vector<double> x, y;
  Stroke stroke;
  Marker marker = Marker::none;
  double marker_size = 0;  ///< px
  std::size_t every = 0, first = 0;
};

/// A marker at a data point.
struct Mark {
  double x = 0, y = 0;
  Marker marker = Marker::circle;
  double size = 8;  ///< px
  Rgb colour;
  double lw = 1;  ///< px
};

/// A line across the panel at x = at (vertical) or y = at.
struct Rule {
  bool vertical = false;
  double at = 0;
  Stroke stroke;
};

/// A straight line between two data points.
struct Segment {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  Stroke stroke;
};

/// A circle of radius r (data units, x's scale) about a data point.
struct Circle {
  double x = 0, y = 0, r = 0;
  Stroke stroke;
};

/// An arrow between two data points, its head `head` px long.
struct Arrow {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  Stroke stroke;
  double head = 8;
};

/// Text at a data point (x NaN: the panel's right edge), moved by (dx, dy)
/// px; not clipped.
struct Note {
  double x = std::numeric_limits<double>::quiet_NaN(), y = 0;
  double dx = 0, dy = 0;
  std::string text;
  double size = 12;  ///< px
  Rgb colour;
  HAlign h = HAlign::left;
  VAlign v = VAlign::baseline;
};

/// A grey image (row 0 at the top) over the whole panel area, its white
/// pixels left out: the world's map.
struct GreyMap {
  std::vector<std::uint8_t> px;
  int w = 0, h = 0;
};

/// One plot area with its axes and what is drawn in it, in this order:
/// grid and axes, the map, then clipped to the area the series, rules,
/// segments, circles, arrows and marks; the notes; the frame again.
struct Panel {
  Area area;
  Axis x, y;
  AxesStyle style;
  std::shared_ptr<const GreyMap> map;
  std::vector<Series> series;
  std::vector<Rule> rules;
  std::vector<Segment> segments;
  std::vector<Circle> circles;
  std::vector<Arrow> arrows;
  std::vector<Mark> marks;
  std::vector<Note> notes;
};

/// Text in page pixels (a title, a time stamp).
struct Text {
  double x = 0, y = 0;
  std::string text;
  double size = 12;
  Rgb colour;
  HAlign h = HAlign::centre;
  VAlign v = VAlign::middle;
};

/// A page: w x h px at dpi, its panels, texts and key (drawn last, its top
/// left corner at key_at; none if `key` is empty).
struct Figure {
  int w = 640, h = 480;
  double dpi = 96;
  std::vector<Panel> panels;
  std::vector<Text> texts;
  std::vector<KeyEntry> key;
  KeyStyle key_style;
  Pt key_at;
};

/// Draws `f` on `c` (a page of f.w x f.h px).
void draw(const Figure& f, Canvas& c);
/// draw() on a new page of `format`: the file's bytes.
std::string render(const Figure& f, Format format);

}  // namespace formsim::figure
