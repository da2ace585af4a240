// formsim figure: pages drawn in process, for the run's plots and
// animation: one drawing code on cairo's surfaces, the image surface for
// PNG and raw pixels (the GIF's frames), the PDF surface and the SVG
// surface. cairo writes every file (its PNG writer is libpng's).
//
// Coordinates are pixels of the page at its resolution (dpi), y down. A
// PNG has exactly that many pixels; a PDF or SVG page is the same size in
// points (w * 72 / dpi), so one layout gives every format. Text is DejaVu
// Sans (fonts-dejavu-core), found by fontconfig: cairo embeds a subset of
// it in the PDF (its text can be searched and copied) and writes the SVG's
// text as glyph outlines (as matplotlib does by default).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace formsim::figure {

struct Rgb {
  double r = 0, g = 0, b = 0;
  /// From "#rrggbb"; black if it is not that.
  static Rgb hex(const std::string& s);
};

struct Pt {
  double x = 0, y = 0;
};

enum class Format { png, pdf, svg, pixels };

/// Line dash patterns, numbered as gnuplot's dash types.
enum class Dash {
  solid = 1,
  dashed = 2,
  dotted = 3,
  dash_dot = 4,
  dash_dot_dot = 5
};

/// Point shapes, numbered as gnuplot's point types (1 plus, 2 cross, 4/5
/// square, 6/7 circle, 8/9 triangle, 10/11 down triangle, 12/13 diamond,
/// 14/15 pentagon; odd ones filled).
enum class Marker {
  none = 0,
  plus = 1,
  cross = 2,
  square_open = 4,
  square = 5,
  circle_open = 6,
  circle = 7,
  triangle_open = 8,
  triangle = 9,
  triangle_down_open = 10,
  triangle_down = 11,
  diamond_open = 12,
  diamond = 13,
  pentagon_open = 14,
  pentagon = 15
};

struct Stroke {
  Rgb colour;
  double width = 1;  ///< px
  Dash dash = Dash::solid;
};

enum class HAlign { left, centre, right };
enum class VAlign { top, middle, baseline, bottom };

class Canvas {
 public:
  /// A white page of w x h px at `dpi`.
  Canvas(Format format, int w_px, int h_px, double dpi = 96);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const { return w_; }
  int height() const { return h_; }
  Format format() const { return format_; }

  void fillRect(double x, double y, double w, double h, const Rgb& c);
  void strokeRect(double x, double y, double w, double h, const Stroke& s);
  void polyline(const std::vector<Pt>& p, const Stroke& s);
  /// A long polyline (a curve of thousands of points): on raster pages
  /// anti-aliased with cairo's fast rasteriser (5x faster than its best for
  /// a decimated curve's zigzags), elsewhere as polyline().
  void curve(const std::vector<Pt>& p, const Stroke& s);
  void segment(Pt a, Pt b, const Stroke& s) { polyline({a, b}, s); }
  void circle(Pt c, double r, const Stroke& s);
  /// A marker of `size` px (its bounding box) centred on `c`.
  void marker(Pt c, Marker m, double size, const Rgb& colour, double lw);
  /// A line from `a` to `b` ending in a filled head `head` px long.
  void arrow(Pt a, Pt b, const Stroke& s, double head);
  /// A grey image (row 0 at the top), drawn unsmoothed into the rectangle;
  /// `white_clear`: its white pixels are left out (a map over a grid: the
  /// grid shows on free space, not on walls).
  void greyImage(const std::vector<std::uint8_t>& grey, int w, int h, double x,
                 double y, double dw, double dh, bool white_clear = false);
  /// Another raster page (png or pixels) of the same size painted over
  /// this one: a frame's fixed background drawn once.
  void paint(const Canvas& other);
  void clip(double x, double y, double w, double h);
  void unclip();

  /// Text of `size` px. `rich`: gnuplot's enhanced subset, a_b, a_{bc}
  /// (subscript) and a^{bc} (superscript); otherwise drawn as it is.
  double textWidth(const std::string& text, double size, bool rich = false);
  void text(const std::string& text, double x, double y, double size,
            const Rgb& c, HAlign h, VAlign v, bool vertical = false,
            bool rich = false);

  /// The file's bytes (PNG, PDF or SVG); the page cannot be drawn on after.
  std::string finish();
  /// The page's pixels in place: row r at data() + r * stride(), each
  /// 0x00RRGGBB (Format::pixels or png; null otherwise).
  const std::uint32_t* data() const;
  int stride() const;  ///< in pixels

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Format format_;
  int w_, h_;
};

/// Does once what the first pages of a process would otherwise do on the
/// way: fontconfig's set-up, the text font's metrics and glyph images at
/// each of `sizes_px` (and its sub/superscript size).
/// Thread-safe; a run calls it beside the simulation, so the figures drawn
/// after it find all of that ready.
void warmUp(const std::vector<double>& sizes_px);

}  // namespace formsim::figure
