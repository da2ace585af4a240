#include "formsim/figure/canvas.h"

#include <cairo-pdf.h>
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "numbers.h"
#include "pdf.h"
#include "rle_deflate.h"
#include "truetype.h"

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
  cairo_t* cr = nullptr;  // svg: for the font's metrics only
  std::string bytes;      // PDF written by cairo; SVG's elements
  bool finished = false;
  bool svg = false;
  int clips = 0, open_clips = 0;
  /// Raster pages: the clips in force (x0, y0, x1, y1), innermost last.
  std::vector<std::array<double, 4>> clip_rects;
  void num(double v) {
    char b[32];
    bytes.append(b, detail::fixed2(b, std::isfinite(v) ? v : 0.0));
  }
  void attr(const char* name, double v) {
    bytes += ' ';
    bytes += name;
    bytes += "=\"";
    num(v);
    bytes += '"';
  }
  static std::string hex(const Rgb& c) {
    char b[8];
    std::snprintf(b, sizeof b, "#%02x%02x%02x",
                  int(std::lround(std::clamp(c.r, 0.0, 1.0) * 255)),
                  int(std::lround(std::clamp(c.g, 0.0, 1.0) * 255)),
                  int(std::lround(std::clamp(c.b, 0.0, 1.0) * 255)));
    return b;
  }
  /// stroke="..." and its width, dashes and caps.
  void strokeAttrs(const Stroke& s) {
    bytes += " fill=\"none\" stroke=\"" + hex(s.colour) + '"';
    attr("stroke-width", s.width);
    bool round = false;
    const std::vector<double> d = dashPattern(s, round);
    if (d.empty()) return;
    bytes += " stroke-dasharray=\"";
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (i) bytes += ',';
      num(d[i]);
    }
    bytes += '"';
    if (round) bytes += " stroke-linecap=\"round\"";
  }
  void pathStart() { bytes += "<path d=\""; }
  void move(double x, double y) {
    bytes += 'M';
    num(x);
    bytes += ' ';
    num(y);
  }
  void line(double x, double y) {
    bytes += 'L';
    num(x);
    bytes += ' ';
    num(y);
  }

  // A PDF page written here (null: cairo's PDF surface, the fallback
  // when the font is not a TrueType file); cr then gives metrics only.
  std::unique_ptr<detail::PdfPage> pdf;

  // Paths on a cairo page or the PDF page.
  void moveTo(double x, double y) {
    pdf ? pdf->moveTo(x, y) : cairo_move_to(cr, x, y);
  }
  void lineTo(double x, double y) {
    pdf ? pdf->lineTo(x, y) : cairo_line_to(cr, x, y);
  }
  void closePath() { pdf ? pdf->closePath() : cairo_close_path(cr); }
  void rect(double x, double y, double w, double h) {
    pdf ? pdf->rect(x, y, w, h) : cairo_rectangle(cr, x, y, w, h);
  }
  void circlePath(double x, double y, double r) {
    if (pdf) {
      pdf->circle(x, y, r);
      return;
    }
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, r, 0, 2 * M_PI);
  }
  void strokePath(const Stroke& s) {
    if (!pdf) {
      stroke(cr, s);
      return;
    }
    bool round = false;
    const std::vector<double> d = dashPattern(s, round);
    pdf->strokeColour(s.colour.r, s.colour.g, s.colour.b);
    pdf->lineWidth(s.width);
    pdf->dash(d, round);
    pdf->stroke();
  }
  void fillPath(const Rgb& c) {
    if (!pdf) {
      colour(cr, c);
      cairo_fill(cr);
      return;
    }
    pdf->fillColour(c.r, c.g, c.b);
    pdf->fill();
  }

  ~Impl() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
};

namespace {
/// The text's font file for the PDF pages, found as cairo finds "DejaVu
/// Sans" (fontconfig); null if it is not a TrueType file, and the PDF
/// pages are then cairo's.
const detail::TrueTypeFont* pdfFont() {
  static std::once_flag once;
  static std::unique_ptr<detail::TrueTypeFont> font;
  std::call_once(once, [] {
    FcPattern* pat =
        FcNameParse(reinterpret_cast<const FcChar8*>("DejaVu Sans"));
    if (!pat) return;
    FcConfigSubstitute(nullptr, pat, FcMatchPattern);
    FcDefaultSubstitute(pat);
    FcResult res = FcResultNoMatch;
    FcPattern* match = FcFontMatch(nullptr, pat, &res);
    FcPatternDestroy(pat);
    if (!match) return;
    FcChar8* file = nullptr;
    int index = 0;
    if (FcPatternGetString(match, FC_FILE, 0, &file) == FcResultMatch &&
        FcPatternGetInteger(match, FC_INDEX, 0, &index) == FcResultMatch &&
        index == 0) {
      try {
        font = std::make_unique<detail::TrueTypeFont>(
            reinterpret_cast<const char*>(file));
      } catch (const std::exception&) {
        font.reset();  // not TrueType: cairo's PDF pages
      }
    }
    FcPatternDestroy(match);
  });
  return font.get();
}
}  // namespace

Canvas::Canvas(Format format, int w_px, int h_px, double dpi)
    : impl_(std::make_unique<Impl>()), format_(format), w_(w_px), h_(h_px) {
  const double pt = 72.0 / dpi;
  switch (format) {
    case Format::png:
    case Format::pixels:
      impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w_, h_);
      break;
    case Format::pdf:
      if (const detail::TrueTypeFont* f = pdfFont()) {
        // Written here (cairo's PDF writer took a third of the plots'
        // CPU); cairo gives the font's metrics, from the same file.
        impl_->pdf = std::make_unique<detail::PdfPage>(w_, h_, pt, *f);
        impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1);
        break;
      }
      impl_->surface = cairo_pdf_surface_create_for_stream(
          append, &impl_->bytes, w_ * pt, h_ * pt);
      // Same run, same bytes: no creation time of its own.
      cairo_pdf_surface_set_metadata(impl_->surface,
                                     CAIRO_PDF_METADATA_CREATE_DATE,
                                     "2000-01-01T00:00:00");
      cairo_pdf_surface_set_metadata(impl_->surface, CAIRO_PDF_METADATA_CREATOR,
                                     "formsim");
      break;
    case Format::svg:
      // Written here (cairo's SVG writer takes 5 us per path point); cairo
      // gives the font's metrics.
      impl_->svg = true;
      impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1);
      break;
  }
  if (cairo_surface_status(impl_->surface) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(
        std::string("cairo: cannot make a page: ") +
        cairo_status_to_string(cairo_surface_status(impl_->surface)));
  impl_->cr = cairo_create(impl_->surface);
  cairo_t* cr = impl_->cr;
  if (format == Format::pdf && !impl_->pdf) cairo_scale(cr, pt, pt);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         CAIRO_FONT_WEIGHT_NORMAL);
  // Every page asks for the same font options (no hinting, grey
  // anti-aliasing, as a PDF's): cairo resolves a font once, with the
  // options of the first page that uses it, so pages asking for different
  // ones would draw glyphs as whichever thread came first (measured: PNG
  // titles differed between runs). The same unhinted metrics also give
  // every format the same layout.
  cairo_font_options_t* fo = cairo_font_options_create();
  cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
  cairo_set_font_options(cr, fo);
  cairo_font_options_destroy(fo);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  if (impl_->pdf) {
    impl_->rect(0, 0, w_, h_);
    impl_->fillPath({1, 1, 1});
  }
  if (impl_->svg) {
    std::string& b = impl_->bytes;
    b = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<svg xmlns=\"http://www.w3.org/2000/svg\" "
        "xmlns:xlink=\"http://www.w3.org/1999/xlink\" version=\"1.1\"";
    impl_->bytes += " width=\"";
    impl_->num(w_ * pt);
    b += "pt\" height=\"";
    impl_->num(h_ * pt);
    b += "pt\" viewBox=\"0 0 " + std::to_string(w_) + ' ' + std::to_string(h_) +
         "\" font-family=\"DejaVu Sans, Bitstream Vera Sans, Verdana, "
         "sans-serif\" stroke-linejoin=\"round\">\n"
         "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  }
}

Canvas::~Canvas() = default;

void Canvas::fillRect(double x, double y, double w, double h, const Rgb& c) {
  if (impl_->svg) {
    Impl& m = *impl_;
    m.bytes += "<rect";
    m.attr("x", x);
    m.attr("y", y);
    m.attr("width", w);
    m.attr("height", h);
    m.bytes += " fill=\"" + Impl::hex(c) + "\"/>\n";
    return;
  }
  impl_->rect(x, y, w, h);
  impl_->fillPath(c);
}

void Canvas::strokeRect(double x, double y, double w, double h,
                        const Stroke& s) {
  if (impl_->svg) {
    polyline({{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}, {x, y}}, s);
    return;
  }
  impl_->rect(x, y, w, h);
  impl_->strokePath(s);
}

void Canvas::polyline(const std::vector<Pt>& p, const Stroke& s) {
  if (p.size() < 2) return;
  if (impl_->svg) {
    Impl& m = *impl_;
    m.pathStart();
    bool pen = false;
    for (const Pt& q : p) {
      if (!std::isfinite(q.x) || !std::isfinite(q.y)) {
        pen = false;
        continue;
      }
      if (pen)
        m.line(q.x, q.y);
      else
        m.move(q.x, q.y);
      pen = true;
    }
    m.bytes += '"';
    m.strokeAttrs(s);
    m.bytes += "/>\n";
    return;
  }
  Impl& m = *impl_;
  bool pen = false;
  for (const Pt& q : p) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) {
      pen = false;  // a gap
      continue;
    }
    if (pen)
      m.lineTo(q.x, q.y);
    else
      m.moveTo(q.x, q.y);
    pen = true;
  }
  m.strokePath(s);
}

void Canvas::curve(const std::vector<Pt>& p, const Stroke& s) {
  const bool raster = format_ == Format::png || format_ == Format::pixels;
  // Bevel joins: a curve's thousands of vertices each took a round join's
  // polygon (measured: a velocity page 30 -> 24 ms, an animation frame
  // 3.3 -> 1.9 ms); at 1 to 3 px the joins look the same.
  if (raster) {
    cairo_set_antialias(impl_->cr, CAIRO_ANTIALIAS_FAST);
    cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_BEVEL);
  }
  polyline(p, s);
  if (raster) {
    cairo_set_antialias(impl_->cr, CAIRO_ANTIALIAS_DEFAULT);
    cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_ROUND);
  }
}

void Canvas::circle(Pt c, double r, const Stroke& s) {
  if (impl_->svg) {
    Impl& m = *impl_;
    m.bytes += "<circle";
    m.attr("cx", c.x);
    m.attr("cy", c.y);
    m.attr("r", r);
    m.strokeAttrs(s);
    m.bytes += "/>\n";
    return;
  }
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
  if (impl_->svg) {
    Impl& im = *impl_;
    if (circle_r > 0) {
      im.bytes += "<circle";
      im.attr("cx", c.x);
      im.attr("cy", c.y);
      im.attr("r", circle_r);
    } else {
      im.pathStart();
      for (std::size_t k = 0; k < poly.size(); ++k)
        k ? im.line(poly[k].x, poly[k].y) : im.move(poly[k].x, poly[k].y);
      im.bytes += "Z\"";
    }
    if (filled)
      im.bytes += " fill=\"" + Impl::hex(col) + '"';
    else
      im.strokeAttrs(st);
    im.bytes += "/>\n";
    return;
  }
  Impl& im = *impl_;
  if (!im.pdf) cairo_new_path(im.cr);
  if (circle_r > 0) {
    im.circlePath(c.x, c.y, circle_r);
  } else {
    for (std::size_t k = 0; k < poly.size(); ++k)
      k ? im.lineTo(poly[k].x, poly[k].y) : im.moveTo(poly[k].x, poly[k].y);
    im.closePath();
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
  if (impl_->svg) {
    Impl& m = *impl_;
    m.pathStart();
    m.move(b.x, b.y);
    m.line(base.x - uy * hw, base.y + ux * hw);
    m.line(base.x + uy * hw, base.y - ux * hw);
    m.bytes += "Z\" fill=\"" + Impl::hex(s.colour) + "\"/>\n";
    return;
  }
  Impl& m = *impl_;
  m.moveTo(b.x, b.y);
  m.lineTo(base.x - uy * hw, base.y + ux * hw);
  m.lineTo(base.x + uy * hw, base.y - ux * hw);
  m.closePath();
  m.fillPath(s.colour);
}

void Canvas::greyImage(const std::vector<std::uint8_t>& grey, int w, int h,
                       double x, double y, double dw, double dh,
                       bool multiply) {
  if (w <= 0 || h <= 0 || grey.size() < std::size_t(w) * std::size_t(h)) return;
  if (impl_->svg) {
    std::vector<std::uint8_t> rgb(grey.size() * 3);
    for (std::size_t k = 0; k < grey.size(); ++k)
      rgb[3 * k] = rgb[3 * k + 1] = rgb[3 * k + 2] = grey[k];
    const std::string png = encodePngRgb(w, h, rgb);
    static const char* k64 =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (std::size_t i = 0; i < png.size(); i += 3) {
      std::uint32_t v = std::uint32_t(std::uint8_t(png[i])) << 16;
      if (i + 1 < png.size()) v |= std::uint32_t(std::uint8_t(png[i + 1])) << 8;
      if (i + 2 < png.size()) v |= std::uint8_t(png[i + 2]);
      b64 += k64[(v >> 18) & 63];
      b64 += k64[(v >> 12) & 63];
      b64 += i + 1 < png.size() ? k64[(v >> 6) & 63] : '=';
      b64 += i + 2 < png.size() ? k64[v & 63] : '=';
    }
    Impl& m = *impl_;
    m.bytes += "<image";
    m.attr("x", x);
    m.attr("y", y);
    m.attr("width", dw);
    m.attr("height", dh);
    m.bytes +=
        " preserveAspectRatio=\"none\" style=\"image-rendering:"
        "pixelated\" xlink:href=\"data:image/png;base64," +
        b64 + "\"/>\n";
    return;
  }
  if (impl_->pdf) {
    impl_->pdf->greyImage(grey, w, h, x, y, dw, dh, multiply);
    return;
  }
  if (format_ == Format::png || format_ == Format::pixels) {
    // Written into the pixels (cairo's scaled multiply took 25 ms for an
    // overview's map): each pixel whose centre is in the rectangle and the
    // clips takes its nearest cell, multiplied as cairo's MULTIPLY.
    double x0 = x, y0 = y, x1 = x + dw, y1 = y + dh;
    for (const auto& r : impl_->clip_rects) {
      x0 = std::max(x0, r[0]);
      y0 = std::max(y0, r[1]);
      x1 = std::min(x1, r[2]);
      y1 = std::min(y1, r[3]);
    }
    const int c0 = std::max(0, int(std::ceil(x0 - 0.5))),
              c1 = std::min(w_, int(std::ceil(x1 - 0.5)));
    const int r0 = std::max(0, int(std::ceil(y0 - 0.5))),
              r1 = std::min(h_, int(std::ceil(y1 - 0.5)));
    if (c0 >= c1 || r0 >= r1) return;
    cairo_surface_t* page = impl_->surface;
    cairo_surface_flush(page);
    unsigned char* data = cairo_image_surface_get_data(page);
    const int stride = cairo_image_surface_get_stride(page);
    std::vector<int> col(std::size_t(c1 - c0));
    for (int c = c0; c < c1; ++c)
      col[std::size_t(c - c0)] =
          std::clamp(int(std::floor((c + 0.5 - x) * w / dw)), 0, w - 1);
    const auto mul = [](std::uint32_t a, std::uint32_t b) {
      const std::uint32_t t = a * b + 0x80;
      return (t + (t >> 8)) >> 8;
    };
    for (int r = r0; r < r1; ++r) {
      const int src =
          std::clamp(int(std::floor((r + 0.5 - y) * h / dh)), 0, h - 1);
      const std::uint8_t* g = grey.data() + std::size_t(src) * std::size_t(w);
      auto* row = reinterpret_cast<std::uint32_t*>(data + r * stride);
      for (int c = c0; c < c1; ++c) {
        const std::uint32_t v = g[col[std::size_t(c - c0)]];
        std::uint32_t& d = row[c];
        if (!multiply)
          d = v << 16 | v << 8 | v;
        else if (v != 255)
          d = mul((d >> 16) & 255, v) << 16 | mul((d >> 8) & 255, v) << 8 |
              mul(d & 255, v);
      }
    }
    cairo_surface_mark_dirty(page);
    return;
  }
  // cairo's PDF pages (the fallback).
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int r = 0; r < h; ++r) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + r * stride);
    for (int c = 0; c < w; ++c) {
      const std::uint32_t g = grey[std::size_t(r) * std::size_t(w) + c];
      row[c] = (g << 16) | (g << 8) | g;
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
  if (multiply) cairo_set_operator(cr, CAIRO_OPERATOR_MULTIPLY);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void Canvas::paint(const Canvas& other) {
  if (other.format_ != Format::png && other.format_ != Format::pixels) return;
  if (impl_->svg || format_ == Format::pdf) return;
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
  if (impl_->svg) {
    Impl& m = *impl_;
    const std::string id = "c" + std::to_string(m.clips++);
    m.bytes += "<clipPath id=\"" + id + "\"><rect";
    m.attr("x", x);
    m.attr("y", y);
    m.attr("width", w);
    m.attr("height", h);
    m.bytes += "/></clipPath>\n<g clip-path=\"url(#" + id + ")\">\n";
    ++m.open_clips;
    return;
  }
  if (impl_->pdf) {
    impl_->pdf->clipRect(x, y, w, h);
    return;
  }
  if (format_ == Format::png || format_ == Format::pixels)
    impl_->clip_rects.push_back({x, y, x + w, y + h});
  cairo_save(impl_->cr);
  cairo_rectangle(impl_->cr, x, y, w, h);
  cairo_clip(impl_->cr);
}

void Canvas::unclip() {
  if (impl_->svg) {
    if (impl_->open_clips > 0) {
      --impl_->open_clips;
      impl_->bytes += "</g>\n";
    }
    return;
  }
  if (!impl_->clip_rects.empty()) impl_->clip_rects.pop_back();
  if (impl_->pdf)
    impl_->pdf->restore();
  else
    cairo_restore(impl_->cr);
}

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
  if (impl_->svg) {
    svgText(t, x, y, size, c, h, v, vertical, rich);
    return;
  }
  cairo_t* cr = impl_->cr;
  cairo_save(cr);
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
  detail::PdfPage* pdf = impl_->pdf.get();
  if (pdf)
    pdf->fillColour(c.r, c.g, c.b);
  else
    colour(cr, c);
  for (const Run& r : runs(t, rich)) {
    if (r.text.empty()) continue;
    const double s = r.level ? kScript * size : size;
    cairo_set_font_size(cr, s);
    const double dy = r.level < 0   ? 0.22 * size
                      : r.level > 0 ? -0.38 * size
                                    : 0;
    if (pdf) {
      // The run's origin (x0, y0 + dy) in the text's frame, on the page.
      const double u = x0, up = y0 + dy;
      const double m[6] = {
          vertical ? 0.0 : 1.0,      vertical ? -1.0 : 0.0,
          vertical ? 1.0 : 0.0,      vertical ? 0.0 : 1.0,
          vertical ? x + up : x + u, vertical ? y - u : y + up};
      pdf->text(r.text, m, s);
    } else {
      cairo_move_to(cr, x0, y0 + dy);
      cairo_show_text(cr, r.text.c_str());
    }
    cairo_text_extents_t e;
    cairo_text_extents(cr, r.text.c_str(), &e);
    x0 += e.x_advance;
  }
  cairo_restore(cr);
}

void Canvas::svgText(const std::string& t, double x, double y, double size,
                     const Rgb& c, HAlign h, VAlign v, bool vertical,
                     bool rich) {
  Impl& m = *impl_;
  cairo_set_font_size(m.cr, size);
  cairo_font_extents_t fe;
  cairo_font_extents(m.cr, &fe);
  const double cap = 0.73 * size;
  const double y0 = v == VAlign::top      ? cap
                    : v == VAlign::middle ? 0.5 * cap
                    : v == VAlign::bottom ? -fe.descent
                                          : 0.0;
  const auto escaped = [](const std::string& s) {
    std::string o;
    for (char ch : s) {
      if (ch == '&')
        o += "&amp;";
      else if (ch == '<')
        o += "&lt;";
      else if (ch == '>')
        o += "&gt;";
      else if (static_cast<unsigned char>(ch) < 0x20)
        o += ' ';
      else
        o += ch;
    }
    return o;
  };
  m.bytes += "<text";
  if (vertical) {
    m.bytes += " transform=\"translate(";
    m.num(x);
    m.bytes += ' ';
    m.num(y);
    m.bytes += ") rotate(-90)\"";
    m.attr("x", 0);
    m.attr("y", y0);
  } else {
    m.attr("x", x);
    m.attr("y", y + y0);
  }
  m.attr("font-size", size);
  m.bytes += std::string(" text-anchor=\"") +
             (h == HAlign::left     ? "start"
              : h == HAlign::centre ? "middle"
                                    : "end") +
             "\" fill=\"" + Impl::hex(c) + "\" xml:space=\"preserve\">";
  double shift = 0;
  for (const Run& r : runs(t, rich)) {
    if (r.text.empty()) continue;
    const double dy = (r.level < 0   ? 0.22 * size
                       : r.level > 0 ? -0.38 * size
                                     : 0) -
                      shift;
    shift += dy;
    m.bytes += "<tspan";
    if (dy != 0) m.attr("dy", dy);
    m.attr("font-size", r.level ? kScript * size : size);
    m.bytes += '>' + escaped(r.text) + "</tspan>";
  }
  m.bytes += "</text>\n";
}

const std::uint32_t* Canvas::data() const {
  if (format_ != Format::png && format_ != Format::pixels) return nullptr;
  cairo_surface_flush(impl_->surface);
  return reinterpret_cast<const std::uint32_t*>(
      cairo_image_surface_get_data(impl_->surface));
}

int Canvas::stride() const {
  if (format_ != Format::png && format_ != Format::pixels) return 0;
  return cairo_image_surface_get_stride(impl_->surface) / 4;
}

std::string Canvas::finish() {
  if (impl_->finished) throw std::logic_error("Canvas::finish twice");
  impl_->finished = true;
  if (format_ == Format::png || format_ == Format::pixels)
    return encodePng(w_, h_, data(), stride());
  if (impl_->svg) {
    while (impl_->open_clips > 0) unclip();
    impl_->bytes += "</svg>\n";
    return std::move(impl_->bytes);
  }
  if (impl_->pdf) return impl_->pdf->finish();
  cairo_destroy(impl_->cr);
  impl_->cr = nullptr;
  cairo_surface_finish(impl_->surface);
  const cairo_status_t st = cairo_surface_status(impl_->surface);
  if (st != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string("cairo: ") +
                             cairo_status_to_string(st));
  return std::move(impl_->bytes);
}

void warmUp(const std::vector<double>& sizes_px) {
  pdfFont();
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

// ---------------------------------------------------------------- PNG --

namespace {
void chunk(std::string& out, const char* type, const std::string& data) {
  const auto n = static_cast<std::uint32_t>(data.size());
  const char len[4] = {char(n >> 24), char(n >> 16), char(n >> 8), char(n)};
  out.append(len, 4);
  std::string body(type, 4);
  body += data;
  out += body;
  const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                          static_cast<uInt>(body.size()));
  const char c[4] = {char(crc >> 24), char(crc >> 16), char(crc >> 8),
                     char(crc)};
  out.append(c, 4);
}
}  // namespace

namespace {
/// PNG bytes from rows of 3-byte pixels, each row `row(r)` filled by the
/// caller's function (RGB order).
template <class FillRow>
std::string pngOf(int w, int h, FillRow fill) {
  // Each row after its filter byte: 2 (up) but the first, which makes a
  // figure's long runs (white, grid lines) zeros; then rleZlib: runs and
  // pixel repeats as matches, each block Huffman-coded (2.5-3x faster than
  // zlib's level 1, files within 7 % of its size; measured on the default
  // run's figures).
  const std::size_t row = std::size_t(w) * 3;
  std::string raw(std::size_t(h) * (row + 1), '\0');
  std::vector<std::uint8_t> prev(row), cur(row);
  for (std::size_t r = 0; r < std::size_t(h); ++r) {
    fill(r, cur.data());
    char* d = &raw[r * (row + 1)];
    *d++ = r ? 2 : 0;
    for (std::size_t k = 0; k < row; ++k)
      d[k] = static_cast<char>(
          static_cast<std::uint8_t>(cur[k] - (r ? prev[k] : 0)));
    std::swap(prev, cur);
  }
  const std::string packed = detail::rleZlib(raw, 3);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  for (int v : {w, h})
    for (int s = 24; s >= 0; s -= 8) ihdr += char((v >> s) & 255);
  ihdr += char(8);  // bit depth
  ihdr += char(2);  // RGB
  ihdr += std::string(3, '\0');
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", packed);
  chunk(out, "IEND", "");
  return out;
}
}  // namespace

std::string encodePngRgb(int w, int h, const std::vector<std::uint8_t>& rgb) {
  if (w <= 0 || h <= 0 || rgb.size() < std::size_t(w) * std::size_t(h) * 3)
    throw std::invalid_argument("encodePngRgb: bad image size");
  const std::size_t row = std::size_t(w) * 3;
  return pngOf(w, h, [&](std::size_t r, std::uint8_t* d) {
    std::copy(rgb.begin() + std::ptrdiff_t(r * row),
              rgb.begin() + std::ptrdiff_t((r + 1) * row), d);
  });
}

std::string encodePng(int w, int h, const std::uint32_t* px, int stride) {
  return pngOf(w, h, [&](std::size_t r, std::uint8_t* d) {
    const std::uint32_t* s = px + r * std::size_t(stride);
    for (int c = 0; c < w; ++c) {
      *d++ = static_cast<std::uint8_t>(s[c] >> 16);
      *d++ = static_cast<std::uint8_t>(s[c] >> 8);
      *d++ = static_cast<std::uint8_t>(s[c]);
    }
  });
}

}  // namespace formsim::figure
