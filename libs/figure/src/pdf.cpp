#include "pdf.h"

#include "numbers.h"

#include <zlib.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "truetype.h"

namespace formsim::figure::detail {

namespace {

std::string deflated(const std::string& raw, int level) {
  uLongf n = compressBound(static_cast<uLong>(raw.size()));
  std::string out(n, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &n,
                reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), level) != Z_OK)
    throw std::runtime_error("PDF: zlib compression failed");
  out.resize(n);
  return out;
}

/// The code points of UTF-8 text (U+FFFD for a malformed byte).
std::vector<std::uint32_t> codePoints(const std::string& s) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80           ? 1
                          : (c >> 5) == 0x6  ? 2
                          : (c >> 4) == 0xe  ? 3
                          : (c >> 3) == 0x1e ? 4
                                             : 0;
    if (n == 0 || i + n > s.size()) {
      out.push_back(0xfffd);
      ++i;
      continue;
    }
    std::uint32_t v = n == 1 ? c : c & (0x7f >> n);
    bool ok = true;
    for (std::size_t k = 1; k < n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) ok = false;
      v = v << 6 | (d & 0x3f);
    }
    out.push_back(ok ? v : 0xfffd);
    i += ok ? n : 1;
  }
  return out;
}

void hex4(std::string& s, unsigned v) {
  static const char* k = "0123456789ABCDEF";
  for (int sh = 12; sh >= 0; sh -= 4) s += k[(v >> sh) & 15];
}

}  // namespace

PdfPage::PdfPage(int w_px, int h_px, double pt_per_px, const TrueTypeFont& f)
    : w_px_(w_px), h_px_(h_px), pt_(pt_per_px), font_(f) {
  ops_.reserve(1 << 16);
  // Page pixels, y down: every coordinate after this is the Canvas's.
  num(pt_);
  ops_ += " 0 0 ";
  num(-pt_);
  ops_ += " 0 ";
  num(h_px_ * pt_);
  ops_ += " cm\n1 j\n";
}

void PdfPage::num(double v) {
  if (!std::isfinite(v)) v = 0;
  char b[40];
  // Trailing zeros (and the point) off: 12.50 -> 12.5, 3.00 -> 3.
  char* e = fixed2(b, v);
  while (e > b && e[-1] == '0') --e;
  if (e > b && e[-1] == '.') --e;
  if (e == b + 2 && b[0] == '-' && b[1] == '0') e = b + 1, b[0] = '0';
  ops_.append(b, e);
}

void PdfPage::pair(double x, double y, const char* op) {
  num(x);
  ops_ += ' ';
  num(y);
  ops_ += ' ';
  ops_ += op;
  ops_ += '\n';
}

void PdfPage::moveTo(double x, double y) { pair(x, y, "m"); }
void PdfPage::lineTo(double x, double y) { pair(x, y, "l"); }

void PdfPage::curveTo(double x1, double y1, double x2, double y2, double x3,
                      double y3) {
  num(x1);
  ops_ += ' ';
  num(y1);
  ops_ += ' ';
  num(x2);
  ops_ += ' ';
  num(y2);
  ops_ += ' ';
  pair(x3, y3, "c");
}

void PdfPage::closePath() { ops_ += "h\n"; }

void PdfPage::rect(double x, double y, double w, double h) {
  num(x);
  ops_ += ' ';
  num(y);
  ops_ += ' ';
  pair(w, h, "re");
}

void PdfPage::circle(double cx, double cy, double r) {
  const double k = 0.5522847498 * r;
  moveTo(cx + r, cy);
  curveTo(cx + r, cy + k, cx + k, cy + r, cx, cy + r);
  curveTo(cx - k, cy + r, cx - r, cy + k, cx - r, cy);
  curveTo(cx - r, cy - k, cx - k, cy - r, cx, cy - r);
  curveTo(cx + k, cy - r, cx + r, cy - k, cx + r, cy);
  closePath();
}

void PdfPage::colour(double r, double g, double b, const char* op) {
  num(r);
  ops_ += ' ';
  num(g);
  ops_ += ' ';
  num(b);
  ops_ += op;
}

void PdfPage::strokeColour(double r, double g, double b) {
  colour(r, g, b, " RG\n");
}

void PdfPage::fillColour(double r, double g, double b) {
  colour(r, g, b, " rg\n");
}

void PdfPage::lineWidth(double w) {
  num(w);
  ops_ += " w\n";
}

void PdfPage::dash(const std::vector<double>& d, bool round_caps) {
  ops_ += '[';
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i) ops_ += ' ';
    num(d[i]);
  }
  ops_ += round_caps ? "] 0 d 1 J\n" : "] 0 d 0 J\n";
}

void PdfPage::stroke() { ops_ += "S\n"; }
void PdfPage::fill() { ops_ += "f\n"; }
void PdfPage::save() { ops_ += "q\n"; }
void PdfPage::restore() { ops_ += "Q\n"; }

void PdfPage::clipRect(double x, double y, double w, double h) {
  save();
  rect(x, y, w, h);
  ops_ += "W n\n";
}

void PdfPage::text(const std::string& utf8, const double m[6], double size) {
  std::string codes;
  for (std::uint32_t cp : codePoints(utf8)) {
    const std::uint16_t g = font_.glyph(cp);
    glyphs_.insert(g);
    if (g) unicode_.emplace(g, cp);
    hex4(codes, g);
  }
  if (codes.empty()) return;
  ops_ += "BT /F0 ";
  num(size);
  ops_ += " Tf ";
  // Glyph space is y up, the page y down: the text matrix flips it back.
  const double tm[6] = {m[0], m[1], -m[2], -m[3], m[4], m[5]};
  for (double v : tm) {
    num(v);
    ops_ += ' ';
  }
  ops_ += "Tm <" + codes + "> Tj ET\n";
}

void PdfPage::greyImage(const std::vector<std::uint8_t>& grey, int w, int h,
                        double x, double y, double dw, double dh,
                        bool multiply) {
  const std::string raw(grey.begin(),
                        grey.begin() + std::ptrdiff_t(std::size_t(w) * h));
  images_.push_back(deflated(raw, 1));
  image_w_.push_back(w);
  image_h_.push_back(h);
  save();
  if (multiply) {
    multiply_ = true;
    ops_ += "/Gm gs\n";
  }
  num(dw);
  ops_ += " 0 0 ";
  num(-dh);
  ops_ += ' ';
  num(x);
  ops_ += ' ';
  num(y + dh);
  ops_ += " cm /Im" + std::to_string(images_.size() - 1) + " Do\n";
  restore();
}

std::string PdfPage::finish() {
  std::string out = "%PDF-1.4\n%\xe2\xe3\xcf\xd3\n";
  std::vector<std::size_t> at;  // object n's offset at n - 1
  const auto begin = [&]() {
    at.push_back(out.size());
    out += std::to_string(at.size()) + " 0 obj\n";
  };
  const auto stream = [&](const std::string& dict, const std::string& data) {
    out += "<< " + dict + " /Length " + std::to_string(data.size()) +
           " >>\nstream\n";
    out += data;
    out += "\nendstream\nendobj\n";
  };
  const auto ref = [](std::size_t n) { return std::to_string(n) + " 0 R"; };
  const auto pt = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    std::string s(b);
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
    return s;
  };
  const bool text = !glyphs_.empty();
  // Objects: 1 catalog, 2 pages, 3 page, 4 contents, 5 info, then the
  // font's 5 (type 0, CID font, descriptor, file, ToUnicode), the images.
  const std::size_t font0 = 6, image0 = text ? 11 : 6;
  begin();
  out += "<< /Type /Catalog /Pages 2 0 R >>\nendobj\n";
  begin();
  out += "<< /Type /Pages /Kids [3 0 R] /Count 1 >>\nendobj\n";
  begin();
  out += "<< /Type /Page /Parent 2 0 R /MediaBox [ 0 0 " + pt(w_px_ * pt_) +
         ' ' + pt(h_px_ * pt_) + " ] /Contents 4 0 R /Resources << ";
  if (text) out += "/Font << /F0 " + ref(font0) + " >> ";
  if (!images_.empty()) {
    out += "/XObject << ";
    for (std::size_t i = 0; i < images_.size(); ++i)
      out += "/Im" + std::to_string(i) + ' ' + ref(image0 + i) + ' ';
    out += ">> ";
  }
  if (multiply_)
    out += "/ExtGState << /Gm << /Type /ExtGState /BM /Multiply >> >> ";
  out += ">> >>\nendobj\n";
  begin();
  stream("/Filter /FlateDecode", deflated(ops_, 1));
  begin();
  out += "<< /Producer (formsim) /Creator (formsim) >>\nendobj\n";
  if (text) {
    // The subset's tag: six letters from the glyphs it holds.
    std::uint32_t hash = 2166136261u;
    for (std::uint16_t g : glyphs_) hash = (hash ^ g) * 16777619u;
    std::string name;
    for (int k = 0; k < 6; ++k, hash /= 26) name += char('A' + hash % 26);
    name += '+' + font_.postscriptName();
    const double em = 1000.0 / font_.unitsPerEm();
    begin();  // 6
    out += "<< /Type /Font /Subtype /Type0 /BaseFont /" + name +
           " /Encoding /Identity-H /DescendantFonts [" + ref(font0 + 1) +
           "] /ToUnicode " + ref(font0 + 4) + " >>\nendobj\n";
    begin();  // 7
    out += "<< /Type /Font /Subtype /CIDFontType2 /BaseFont /" + name +
           " /CIDSystemInfo << /Registry (Adobe) /Ordering (Identity) "
           "/Supplement 0 >> /FontDescriptor " +
           ref(font0 + 2) + " /CIDToGIDMap /Identity /W [";
    for (auto it = glyphs_.begin(); it != glyphs_.end();) {
      out += ' ' + std::to_string(*it) + " [";
      std::uint16_t last = *it;
      bool first = true;
      // Consecutive glyphs share one list.
      do {
        if (!first) out += ' ';
        first = false;
        out += pt(font_.advance(*it) * em);
        last = *it;
        ++it;
      } while (it != glyphs_.end() && *it == last + 1);
      out += ']';
    }
    out += " ] >>\nendobj\n";
    const int* bb = font_.bbox();
    begin();  // 8
    out += "<< /Type /FontDescriptor /FontName /" + name +
           " /Flags 32 /FontBBox [" + pt(bb[0] * em) + ' ' + pt(bb[1] * em) +
           ' ' + pt(bb[2] * em) + ' ' + pt(bb[3] * em) +
           "] /ItalicAngle 0 /Ascent " + pt(font_.ascent() * em) +
           " /Descent " + pt(font_.descent() * em) + " /CapHeight " +
           pt(font_.capHeight() * em) + " /StemV 80 /FontFile2 " +
           ref(font0 + 3) + " >>\nendobj\n";
    const std::string ttf = font_.subset(glyphs_);
    begin();  // 9
    stream("/Filter /FlateDecode /Length1 " + std::to_string(ttf.size()),
           deflated(ttf, 6));
    std::string cmap =
        "/CIDInit /ProcSet findresource begin\n12 dict begin\nbegincmap\n"
        "/CIDSystemInfo << /Registry (Adobe) /Ordering (UCS) /Supplement 0 "
        ">> def\n/CMapName /Adobe-Identity-UCS def\n/CMapType 2 def\n"
        "1 begincodespacerange\n<0000> <FFFF>\nendcodespacerange\n";
    auto it = unicode_.begin();
    while (it != unicode_.end()) {
      std::string block;
      std::size_t n = 0;
      for (; it != unicode_.end() && n < 100; ++it, ++n) {
        block += '<';
        hex4(block, it->first);
        block += "> <";
        std::uint32_t cp = it->second;
        if (cp > 0xffff) {
          cp -= 0x10000;
          hex4(block, 0xd800 + (cp >> 10));
          hex4(block, 0xdc00 + (cp & 0x3ff));
        } else {
          hex4(block, cp);
        }
        block += ">\n";
      }
      cmap += std::to_string(n) + " beginbfchar\n" + block + "endbfchar\n";
    }
    cmap +=
        "endcmap\nCMapName currentdict /CMap defineresource pop\nend\nend\n";
    begin();  // 10
    stream("", cmap);
  }
  for (std::size_t i = 0; i < images_.size(); ++i) {
    begin();
    stream("/Type /XObject /Subtype /Image /Width " +
               std::to_string(image_w_[i]) + " /Height " +
               std::to_string(image_h_[i]) +
               " /ColorSpace /DeviceGray /BitsPerComponent 8 /Interpolate "
               "false /Filter /FlateDecode",
           images_[i]);
  }
  const std::size_t xref = out.size();
  out += "xref\n0 " + std::to_string(at.size() + 1) + "\n0000000000 65535 f \n";
  for (std::size_t a : at) {
    char b[24];
    std::snprintf(b, sizeof b, "%010zu 00000 n \n", a);
    out += b;
  }
  out += "trailer\n<< /Size " + std::to_string(at.size() + 1) +
         " /Root 1 0 R /Info 5 0 R >>\nstartxref\n" + std::to_string(xref) +
         "\n%%EOF\n";
  return out;
}

}  // namespace formsim::figure::detail
