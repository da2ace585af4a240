#include "formsim/figure/canvas.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>

namespace formsim::figure {

Rgb Rgb::hex(const std::string& s) {
  if (s.size() != 7 || s[0] != '#') return {};
  char* end = nullptr;
  const long v = std::strtol(s.c_str() + 1, &end, 16);
  if (*end) return {};
  return {((v >> 16) & 255) / 255.0, ((v >> 8) & 255) / 255.0,
          (v & 255) / 255.0};
}

namespace {

cairo_status_t append(void* closure, const unsigned char* data,
                      unsigned int n) {
  static_cast<std::string*>(closure)->append(
      reinterpret_cast<const char*>(data), n);
  return CAIRO_STATUS_SUCCESS;
}

void colour(cairo_t* cr, const Rgb& c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
}

/// A dash pattern in px (empty: solid), in units of the line width as
/// gnuplot's look (dashes a few widths long, dots round: `round`).
std::vector<double> dashPattern(const Stroke& s, bool& round) {
  const double w = std::max(1.0, s.width);
  round = s.dash == Dash::dotted;
  std::vector<double> d;
  switch (s.dash) {
    case Dash::solid:
      break;
    case Dash::dashed:
      d = {5, 3};
      break;
    case Dash::dotted:
      d = {0.01 / w, 2.5};
      break;
    case Dash::dash_dot:
      d = {5, 2, 1, 2};
      break;
    case Dash::dash_dot_dot:
      d = {5, 2, 1, 2, 1, 2};
      break;
  }
  for (double& v : d) v *= w;
  return d;
}

void dash(cairo_t* cr, const Stroke& s) {
  bool round = false;
  const std::vector<double> d = dashPattern(s, round);
  cairo_set_line_cap(cr, round ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
  cairo_set_dash(cr, d.empty() ? nullptr : d.data(), int(d.size()), 0);
}

void stroke(cairo_t* cr, const Stroke& s) {
  colour(cr, s.colour);
  cairo_set_line_width(cr, s.width);
  dash(cr, s);
  cairo_stroke(cr);
}

/// Rich text: runs of one level (0 normal, -1 subscript, +1 superscript).
struct Run {
  std::string text;
  int level = 0;
};

std::size_t utf8Len(const std::string& s, std::size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  std::size_t n = c < 0x80 ? 1 : c < 0xe0 ? 2 : c < 0xf0 ? 3 : 4;
  return std::min(n, s.size() - i);
}

std::vector<Run> runs(const std::string& s, bool rich) {
  std::vector<Run> out(1);
  if (!rich) {
    out[0].text = s;
    return out;
  }
  for (std::size_t i = 0; i < s.size();) {
    if ((s[i] == '_' || s[i] == '^') && i + 1 < s.size()) {
      const int level = s[i] == '_' ? -1 : 1;
      std::string part;
      if (s[i + 1] == '{') {
        const auto close = s.find('}', i + 2);
        const auto e = close == std::string::npos ? s.size() : close;
        part = s.substr(i + 2, e - i - 2);
        i = e == s.size() ? e : e + 1;
      } else {
        const std::size_t n = utf8Len(s, i + 1);
        part = s.substr(i + 1, n);
        i += 1 + n;
      }
      out.push_back({part, level});
      out.push_back({});
      continue;
    }
    const std::size_t n = utf8Len(s, i);
    out.back().text += s.substr(i, n);
    i += n;
  }
  return out;
}

constexpr double kScript = 0.7;  // sub/superscript size

}  // namespace

struct Canvas::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  std::string bytes;  // the PDF's or SVG's file, as cairo writes it
  bool finished = false;

  void circlePath(double x, double y, double r) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, r, 0, 2 * M_PI);
  }
  void strokePath(const Stroke& s) { stroke(cr, s); }
  void fillPath(const Rgb& c) {
    colour(cr, c);
    cairo_fill(cr);
  }
  ~Impl() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
};

namespace {

bool raster(Format f) { return f == Format::png || f == Format::pixels; }

/// The page's surface: an image for PNG and pixels, or cairo's PDF or SVG
/// writer appending to `bytes`, w x h pt.
cairo_surface_t* makeSurface(Format f, int w_px, int h_px, double pt,
                             std::string* bytes) {
  switch (f) {
    case Format::png:
    case Format::pixels:
      return cairo_image_surface_create(CAIRO_FORMAT_RGB24, w_px, h_px);
    case Format::pdf: {
      cairo_surface_t* s = cairo_pdf_surface_create_for_stream(
          append, bytes, w_px * pt, h_px * pt);
      // Same run, same bytes: no creation time of its own.
      cairo_pdf_surface_set_metadata(s, CAIRO_PDF_METADATA_CREATE_DATE,
                                     "2000-01-01T00:00:00");
      cairo_pdf_surface_set_metadata(s, CAIRO_PDF_METADATA_CREATOR, "formsim");
      return s;
    }
    case Format::svg: {
      cairo_surface_t* s = cairo_svg_surface_create_for_stream(
          append, bytes, w_px * pt, h_px * pt);
      cairo_svg_surface_restrict_to_version(s, CAIRO_SVG_VERSION_1_1);
      cairo_svg_surface_set_document_unit(s, CAIRO_SVG_UNIT_PT);
      return s;
    }
  }
  return nullptr;
}

/// The same font options on every page (no hinting, grey anti-aliasing,
/// as a PDF's): cairo resolves a font once, with the options of the first
/// page that uses it, so pages asking for different ones would draw glyphs
/// as whichever thread came first (measured: PNG titles differed between
/// runs). The same unhinted metrics also give every format one layout.
void setFont(cairo_t* cr) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         CAIRO_FONT_WEIGHT_NORMAL);
  cairo_font_options_t* fo = cairo_font_options_create();
  cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
  cairo_set_font_options(cr, fo);
  cairo_font_options_destroy(fo);
}

void check(cairo_status_t st, const char* what) {
  if (st != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string("cairo: ") + what + ": " +
                             cairo_status_to_string(st));
}

/// cairo names an SVG's groups and images after the surfaces they come
/// from ("surface215", "image7"), numbered by a counter of the whole
/// process: the same page drawn in another run, or beside other pages,
/// would differ in those names alone. They are renumbered here in the
/// order they first appear (ids and their "#name" references alike), so
/// the same page gives the same bytes.
std::string renumberSvgIds(const std::string& svg) {
  std::string out;
  out.reserve(svg.size());
  std::vector<std::pair<std::string, std::string>> seen;  // old -> new
  int counts[2] = {0, 0};
  static const char* kinds[2] = {"surface", "image"};
  std::size_t i = 0;
  while (i < svg.size()) {
    const char c = svg[i];
    out += c;
    ++i;
    if (c != '"' && c != '#') continue;
    for (int k = 0; k < 2; ++k) {
      const std::size_t n = std::strlen(kinds[k]);
      if (svg.compare(i, n, kinds[k]) != 0) continue;
      std::size_t e = i + n;
      while (e < svg.size() && std::isdigit(static_cast<unsigned char>(svg[e])))
        ++e;
      if (e == i + n || e >= svg.size() || (svg[e] != '"' && svg[e] != ')'))
        continue;
      const std::string name = svg.substr(i, e - i);
      auto it = std::find_if(seen.begin(), seen.end(),
                             [&](const auto& p) { return p.first == name; });
      if (it == seen.end())
        it = seen.insert(seen.end(),
                         {name, kinds[k] + std::to_string(++counts[k])});
      out += it->second;
      i = e;
      break;
    }
  }
  return out;
}

}  // namespace

Canvas::Canvas(Format format, int w_px, int h_px, double dpi)
    : impl_(std::make_unique<Impl>()), format_(format), w_(w_px), h_(h_px) {
  if (w_px <= 0 || h_px <= 0 || !(dpi > 0))
    throw std::invalid_argument("Canvas: bad page size");
  const double pt = 72.0 / dpi;
  impl_->surface = makeSurface(format, w_, h_, pt, &impl_->bytes);
  check(cairo_surface_status(impl_->surface), "cannot make a page");
  impl_->cr = cairo_create(impl_->surface);
  cairo_t* cr = impl_->cr;
  if (!raster(format)) cairo_scale(cr, pt, pt);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  setFont(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
}

Canvas::~Canvas() = default;

void Canvas::fillRect(double x, double y, double w, double h, const Rgb& c) {
  cairo_rectangle(impl_->cr, x, y, w, h);
  impl_->fillPath(c);
}

void Canvas::strokeRect(double x, double y, double w, double h,
                        const Stroke& s) {
  cairo_rectangle(impl_->cr, x, y, w, h);
  impl_->strokePath(s);
}

void Canvas::polyline(const std::vector<Pt>& p, const Stroke& s) {
  Impl& m = *impl_;
  cairo_new_path(m.cr);
  bool pen = false;
  for (const Pt& q : p) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) {
      pen = false;  // a gap
      continue;
    }
    if (pen)
      cairo_line_to(m.cr, q.x, q.y);
    else
      cairo_move_to(m.cr, q.x, q.y);
    pen = true;
  }
  m.strokePath(s);
}

void Canvas::curve(const std::vector<Pt>& p, const Stroke& s) {
  const bool r = raster(format_);
  // Bevel joins: a curve's thousands of vertices each took a round join's
  // polygon (measured: a velocity page 30 -> 24 ms, an animation frame
  // 3.3 -> 1.9 ms); at 1 to 3 px the joins look the same.
  if (r) {
    cairo_set_antialias(impl_->cr, CAIRO_ANTIALIAS_FAST);
    cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_BEVEL);
  }
  polyline(p, s);
  if (r) {
    cairo_set_antialias(impl_->cr, CAIRO_ANTIALIAS_DEFAULT);
    cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_ROUND);
  }
}

void Canvas::circle(Pt c, double r, const Stroke& s) {
  cairo_new_path(impl_->cr);
  impl_->circlePath(c.x, c.y, r);
  impl_->strokePath(s);
}

void Canvas::marker(Pt c, Marker m, double size, const Rgb& col, double lw) {
  if (m == Marker::none || !std::isfinite(c.x) || !std::isfinite(c.y)) return;
  const double r = 0.5 * size;
  const int type = static_cast<int>(m);
  const bool filled = type >= 5 && type % 2 == 1;
  // The shape: open strokes (plus, cross), a circle, or a closed polygon.
  std::vector<std::vector<Pt>> strokes;
  std::vector<Pt> poly;
  double circle_r = 0;
  switch (m) {
    case Marker::plus:
      strokes = {{{c.x - r, c.y}, {c.x + r, c.y}},
                 {{c.x, c.y - r}, {c.x, c.y + r}}};
      break;
    case Marker::cross:
      strokes = {{{c.x - r, c.y - r}, {c.x + r, c.y + r}},
                 {{c.x - r, c.y + r}, {c.x + r, c.y - r}}};
      break;
    case Marker::square_open:
    case Marker::square: {
      const double h = 0.8 * r;
      poly = {{c.x - h, c.y - h},
              {c.x + h, c.y - h},
              {c.x + h, c.y + h},
              {c.x - h, c.y + h}};
      break;
    }
    case Marker::circle_open:
    case Marker::circle:
      circle_r = 0.85 * r;
      break;
    case Marker::triangle_open:
    case Marker::triangle:
      poly = {{c.x, c.y - r},
              {c.x + 0.95 * r, c.y + 0.65 * r},
              {c.x - 0.95 * r, c.y + 0.65 * r}};
      break;
    case Marker::triangle_down_open:
    case Marker::triangle_down:
      poly = {{c.x, c.y + r},
              {c.x + 0.95 * r, c.y - 0.65 * r},
              {c.x - 0.95 * r, c.y - 0.65 * r}};
      break;
    case Marker::diamond_open:
    case Marker::diamond:
      poly = {{c.x, c.y - r}, {c.x + r, c.y}, {c.x, c.y + r}, {c.x - r, c.y}};
      break;
    case Marker::pentagon_open:
    case Marker::pentagon:
      for (int k = 0; k < 5; ++k) {
        const double a = -M_PI / 2 + k * 2 * M_PI / 5;
        poly.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
      }
      break;
    case Marker::none:
      break;
  }
  const Stroke st{col, lw, Dash::solid};
  if (!strokes.empty()) {
    for (const auto& q : strokes) polyline(q, st);
    return;
  }
  Impl& im = *impl_;
  cairo_new_path(im.cr);
  if (circle_r > 0) {
    im.circlePath(c.x, c.y, circle_r);
  } else {
    for (std::size_t k = 0; k < poly.size(); ++k)
      k ? cairo_line_to(im.cr, poly[k].x, poly[k].y)
        : cairo_move_to(im.cr, poly[k].x, poly[k].y);
    cairo_close_path(im.cr);
  }
  if (filled)
    im.fillPath(col);
  else
    im.strokePath(st);
}

void Canvas::arrow(Pt a, Pt b, const Stroke& s, double head) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  if (!(len > 0)) return;
  const double ux = dx / len, uy = dy / len;
  const double hl = std::min(head, len);
  const Pt base{b.x - ux * hl, b.y - uy * hl};
  polyline({a, base}, s);
  const double hw = hl * std::tan(25.0 * M_PI / 180.0);
  Impl& m = *impl_;
  cairo_move_to(m.cr, b.x, b.y);
  cairo_line_to(m.cr, base.x - uy * hw, base.y + ux * hw);
  cairo_line_to(m.cr, base.x + uy * hw, base.y - ux * hw);
  cairo_close_path(m.cr);
  m.fillPath(s.colour);
}

void Canvas::greyImage(const std::vector<std::uint8_t>& grey, int w, int h,
                       double x, double y, double dw, double dh,
                       bool white_clear) {
  if (w <= 0 || h <= 0 || grey.size() < std::size_t(w) * std::size_t(h)) return;
  // Premultiplied ARGB: a white cell left out is all zeros.
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  check(cairo_surface_status(img), "cannot make an image");
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int r = 0; r < h; ++r) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + r * stride);
    for (int c = 0; c < w; ++c) {
      const std::uint32_t g = grey[std::size_t(r) * std::size_t(w) + c];
      row[c] =
          white_clear && g == 255 ? 0u : 0xff000000u | g << 16 | g << 8 | g;
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_t* cr = impl_->cr;
  cairo_save(cr);
  cairo_rectangle(cr, x, y, dw, dh);
  cairo_clip(cr);
  cairo_translate(cr, x, y);
  cairo_scale(cr, dw / w, dh / h);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void Canvas::paint(const Canvas& other) {
  if (!raster(other.format_) || !raster(format_)) return;
  cairo_surface_t* src = other.impl_->surface;
  cairo_surface_t* dst = impl_->surface;
  cairo_surface_flush(src);
  if (other.w_ == w_ && other.h_ == h_ &&
      cairo_image_surface_get_stride(src) ==
          cairo_image_surface_get_stride(dst)) {
    // Two opaque pages of one size: the pixels copied as they are.
    cairo_surface_flush(dst);
    std::memcpy(
        cairo_image_surface_get_data(dst), cairo_image_surface_get_data(src),
        std::size_t(cairo_image_surface_get_stride(src)) * std::size_t(h_));
    cairo_surface_mark_dirty(dst);
    return;
  }
  cairo_set_source_surface(impl_->cr, src, 0, 0);
  cairo_paint(impl_->cr);
}

void Canvas::clip(double x, double y, double w, double h) {
  cairo_save(impl_->cr);
  cairo_new_path(impl_->cr);
  cairo_rectangle(impl_->cr, x, y, w, h);
  cairo_clip(impl_->cr);
}

void Canvas::unclip() { cairo_restore(impl_->cr); }

double Canvas::textWidth(const std::string& t, double size, bool rich) {
  cairo_t* cr = impl_->cr;
  double w = 0;
  for (const Run& r : runs(t, rich)) {
    if (r.text.empty()) continue;
    cairo_set_font_size(cr, r.level ? kScript * size : size);
    cairo_text_extents_t e;
    cairo_text_extents(cr, r.text.c_str(), &e);
    w += e.x_advance;
  }
  return w;
}

void Canvas::text(const std::string& t, double x, double y, double size,
                  const Rgb& c, HAlign h, VAlign v, bool vertical, bool rich) {
  cairo_t* cr = impl_->cr;
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2);
  cairo_set_font_size(cr, size);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double w = textWidth(t, size, rich);
  double x0 = h == HAlign::left ? 0 : h == HAlign::centre ? -0.5 * w : -w;
  // DejaVu's ascent includes room for accents: the cap height (0.73 em)
  // is what "top" and "middle" align.
  const double cap = 0.73 * size;
  const double y0 = v == VAlign::top      ? cap
                    : v == VAlign::middle ? 0.5 * cap
                    : v == VAlign::bottom ? -fe.descent
                                          : 0.0;
  colour(cr, c);
  for (const Run& r : runs(t, rich)) {
    if (r.text.empty()) continue;
    const double s = r.level ? kScript * size : size;
    cairo_set_font_size(cr, s);
    const double dy = r.level < 0   ? 0.22 * size
                      : r.level > 0 ? -0.38 * size
                                    : 0;
    cairo_move_to(cr, x0, y0 + dy);
    cairo_show_text(cr, r.text.c_str());
    cairo_text_extents_t e;
    cairo_text_extents(cr, r.text.c_str(), &e);
    x0 += e.x_advance;
  }
  cairo_restore(cr);
}

const std::uint32_t* Canvas::data() const {
  if (!raster(format_)) return nullptr;
  cairo_surface_flush(impl_->surface);
  return reinterpret_cast<const std::uint32_t*>(
      cairo_image_surface_get_data(impl_->surface));
}

int Canvas::stride() const {
  if (!raster(format_)) return 0;
  return cairo_image_surface_get_stride(impl_->surface) / 4;
}

std::string Canvas::finish() {
  if (impl_->finished) throw std::logic_error("Canvas::finish twice");
  impl_->finished = true;
  if (raster(format_)) {
    std::string png;
    cairo_surface_flush(impl_->surface);
    check(cairo_surface_write_to_png_stream(impl_->surface, append, &png),
          "cannot write the PNG");
    return png;
  }
  cairo_destroy(impl_->cr);
  impl_->cr = nullptr;
  cairo_surface_finish(impl_->surface);
  check(cairo_surface_status(impl_->surface), "cannot write the page");
  if (format_ == Format::svg) return renumberSvgIds(impl_->bytes);
  return std::move(impl_->bytes);
}

void warmUp(const std::vector<double>& sizes_px) {
  // The characters the figures use: ASCII, Greek (θ, ω), ±, degrees.
  std::string all;
  for (char ch = 32; ch < 127; ++ch) all += ch;
  all += "θωαβγδεμπσφψ±°·–";
  Canvas c(Format::pixels, 64, 32);
  for (double size : sizes_px)
    for (double s : {size, kScript * size}) {
      c.text(all, 0, 16, s, {}, HAlign::left, VAlign::baseline);
      c.text(all, 16, 16, s, {}, HAlign::left, VAlign::baseline, true);
    }
}

}  // namespace formsim::figure
