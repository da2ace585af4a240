// formsim figure (internal): a one-page PDF written directly: paths,
// colours, dashes, rectangular clips, grey images (optionally multiplied
// over the page) and text in one embedded TrueType font, subset to the
// glyphs the page uses, with a ToUnicode map so the text can be searched
// and copied. Coordinates are the page's pixels, y down, as the Canvas's.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace formsim::figure::detail {

class TrueTypeFont;

class PdfPage {
 public:
  /// A page of w_px x h_px pixels at `pt_per_px` points each; text in
  /// `font` (which must outlive the page).
  PdfPage(int w_px, int h_px, double pt_per_px, const TrueTypeFont& font);

  void moveTo(double x, double y);
  void lineTo(double x, double y);
  void curveTo(double x1, double y1, double x2, double y2, double x3,
               double y3);
  void closePath();
  void rect(double x, double y, double w, double h);
  /// A full circle as four cubic arcs.
  void circle(double cx, double cy, double r);

  void strokeColour(double r, double g, double b);
  void fillColour(double r, double g, double b);
  void lineWidth(double w);
  /// Dash lengths in px (empty: solid) and round (true) or butt caps.
  void dash(const std::vector<double>& d, bool round_caps);
  void stroke();
  void fill();

  /// Saves the graphics state and clips to a rectangle; restore() ends it.
  void clipRect(double x, double y, double w, double h);
  void save();
  void restore();

  /// UTF-8 text with its baseline's start at the origin of the matrix
  /// [a b c d e f] (page px, y down; the glyphs upright for a = d = 1),
  /// `size` px high, filled in the current fill colour.
  void text(const std::string& utf8, const double m[6], double size);

  /// A grey image (row 0 at the top) in the rectangle, unsmoothed;
  /// `multiply`: multiplied over the page.
  void greyImage(const std::vector<std::uint8_t>& grey, int w, int h, double x,
                 double y, double dw, double dh, bool multiply);

  /// The PDF file.
  std::string finish();

 private:
  void num(double v);
  void pair(double x, double y, const char* op);
  void colour(double r, double g, double b, const char* op);
  std::string ops_;
  int w_px_, h_px_;
  double pt_;
  const TrueTypeFont& font_;
  std::set<std::uint16_t> glyphs_;
  std::map<std::uint16_t, std::uint32_t> unicode_;  // glyph -> code point
  std::vector<std::string> images_;  // deflated grey image streams
  std::vector<int> image_w_, image_h_;
  bool multiply_ = false;
};

}  // namespace formsim::figure::detail
