// libs/figure on its own: ticks, the GIF's palette and file (written and
// decoded by giflib), and cairo's PNG (read back by libpng), SVG and PDF
// pages (read back by poppler).
#include <gif_lib.h>
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "formsim/figure/axes.h"
#include "formsim/figure/canvas.h"
#include "formsim/figure/figure.h"
#include "formsim/figure/gif.h"
#include "test_util.h"

namespace fg = formsim::figure;

TEST(Ticks, AreOneTwoOrFiveTimesAPowerOfTen) {
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
           {0, 1}, {-0.22, 0.22}, {0, 200}, {-3.7, 12.4}, {1e-3, 2e-3}}) {
    double step = 0;
    const auto t = fg::niceTicks(lo, hi, 6, &step);
    ASSERT_GE(t.size(), 3u) << lo << " " << hi;
    const double m = step / std::pow(10.0, std::floor(std::log10(step)));
    EXPECT_TRUE(std::abs(m - 1) < 1e-9 || std::abs(m - 2) < 1e-9 ||
                std::abs(m - 5) < 1e-9)
        << m;
    for (double v : t) {
      EXPECT_GE(v, lo - 1e-9 * step);
      EXPECT_LE(v, hi + 1e-9 * step);
    }
    double a = lo, b = hi;
    fg::niceRange(a, b, 6);
    EXPECT_LE(a, lo);
    EXPECT_GE(b, hi);
  }
  double a = 0.12, b = 0.12;  // a flat curve still gets a range
  fg::niceRange(a, b, 6);
  EXPECT_LT(a, 0.12);
  EXPECT_GT(b, 0.12);
}

TEST(Axes, MapDataToTheAreaLinearAndLog) {
  fg::Canvas c(fg::Format::pixels, 100, 100);
  fg::Axes a(c, {10, 10, 90, 90}, {0, 8, false, ""}, {1e-3, 1e1, true, ""}, {});
  EXPECT_DOUBLE_EQ(a.X(0), 10);
  EXPECT_DOUBLE_EQ(a.X(8), 90);
  EXPECT_NEAR(a.Y(1e-3), 90, 1e-9);
  EXPECT_NEAR(a.Y(1e-1), 50, 1e-9);
  EXPECT_NEAR(a.Y(1e1), 10, 1e-9);
  fg::Axis x{0, 10, false, ""}, y{0, 1, false, ""};
  fg::equalScale({0, 0, 200, 100}, x, y);  // 20 units / 200 px either way
  EXPECT_NEAR((x.hi - x.lo) / 200, (y.hi - y.lo) / 100, 1e-12);
}

namespace {
/// Palette indices of every frame of a GIF file, decoded by giflib.
std::vector<std::vector<GifByteType>> decode(const std::string& bytes, int& w,
                                             int& h) {
  char path[] = "/tmp/formsim_gif_XXXXXX";
  const int fd = mkstemp(path);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(write(fd, bytes.data(), bytes.size()), ssize_t(bytes.size()));
  close(fd);
  int err = 0;
  GifFileType* g = DGifOpenFileName(path, &err);
  std::vector<std::vector<GifByteType>> out;
  if (g && DGifSlurp(g) == GIF_OK) {
    w = g->SWidth;
    h = g->SHeight;
    for (int i = 0; i < g->ImageCount; ++i)
      out.emplace_back(g->SavedImages[i].RasterBits,
                       g->SavedImages[i].RasterBits + w * h);
  } else {
    ADD_FAILURE() << GifErrorString(g ? g->Error : err);
  }
  if (g) DGifCloseFile(g, &err);
  unlink(path);
  return out;
}
}  // namespace

TEST(Gif, DecodesToThePaletteColoursDrawnEvenThroughTableResets) {
  // Noise over the palette's own colours fills the 4096-code table many
  // times (codes of every width, resets); a flat frame makes long strings.
  const std::vector<fg::Rgb> own{{1, 1, 1},
                                 {0, 0, 0},
                                 {0.84, 0.15, 0.16},
                                 {0.17, 0.63, 0.17},
                                 {0.12, 0.47, 0.71}};
  const int W = 321, H = 173;
  fg::GifWriter g(W, H, 8, own);
  std::mt19937 rng(7);
  std::vector<std::vector<std::uint8_t>> frames(3), want(3);
  for (int f = 0; f < 3; ++f)
    for (int k = 0; k < W * H; ++k) {
      const std::size_t i = f == 0   ? 0
                            : f == 1 ? rng() % own.size()
                                     : (k / 97) % own.size();
      want[f].push_back(static_cast<std::uint8_t>(i));
      for (double v : {own[i].r, own[i].g, own[i].b})
        frames[f].push_back(static_cast<std::uint8_t>(std::lround(v * 255)));
    }
  std::vector<std::string> enc;
  for (const auto& fr : frames) enc.push_back(g.encode(fr));
  int w = 0, h = 0;
  const auto got = decode(g.file(enc), w, h);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(w, W);
  EXPECT_EQ(h, H);
  for (int f = 0; f < 3; ++f) {
    std::size_t bad = 0, first = 0;
    for (std::size_t k = 0; k < want[f].size(); ++k)
      if (want[f][k] != got[f][k] && !bad++) first = k;
    EXPECT_EQ(bad, 0u) << "frame " << f << ": first at " << first << ", "
                       << int(want[f][first]) << " decoded as "
                       << int(got[f][first]);
  }
}

TEST(Gif, APageCodesAsItsPixelsDo) {
  // Anti-aliased strokes and text: many colours off the palette, met by
  // two writers in another order (the colour table fills as it meets them).
  const std::vector<fg::Rgb> own{{1, 1, 1}, {0, 0, 0}, {0.84, 0.15, 0.16}};
  fg::Canvas c(fg::Format::pixels, 160, 120);
  c.circle({60, 60}, 30, {own[2], 2.5, fg::Dash::solid});
  c.text("t = 1.5 s", 80, 20, 13, {}, fg::HAlign::centre, fg::VAlign::middle);
  c.curve({{0, 119}, {80, 40}, {159, 100}}, {{0.1, 0.4, 0.8}, 1.5});
  std::vector<std::uint8_t> rgb;
  for (int r = 0; r < 120; ++r)
    for (int k = 0; k < 160; ++k) {
      const std::uint32_t v = c.data()[std::size_t(r) * c.stride() + k];
      for (int sh : {16, 8, 0})
        rgb.push_back(static_cast<std::uint8_t>(v >> sh));
    }
  const fg::GifWriter a(160, 120, 8, own), b(160, 120, 8, own);
  const std::string from_page = a.encode(c);
  EXPECT_EQ(b.encode(rgb), from_page);
  EXPECT_EQ(a.encode(rgb), b.encode(c));
}

namespace {
/// A PNG's pixels as 0x00RRGGBB, read by libpng; empty if it is not one.
std::vector<std::uint32_t> readPng(const std::string& bytes, int& w, int& h) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&im, bytes.data(), bytes.size()))
    return {};
  im.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> rgb(PNG_IMAGE_SIZE(im));
  if (!png_image_finish_read(&im, nullptr, rgb.data(), 0, nullptr)) return {};
  w = int(im.width);
  h = int(im.height);
  std::vector<std::uint32_t> px(std::size_t(w) * std::size_t(h));
  for (std::size_t k = 0; k < px.size(); ++k)
    px[k] = std::uint32_t(rgb[3 * k]) << 16 |
            std::uint32_t(rgb[3 * k + 1]) << 8 | rgb[3 * k + 2];
  return px;
}
}  // namespace

TEST(Png, CairosFileHoldsThePagesPixels) {
  fg::Canvas c(fg::Format::png, 37, 11, 96);
  c.fillRect(0, 0, 20, 11, {0.84, 0.15, 0.16});
  c.segment({20, 5.5}, {37, 5.5}, {{0, 0, 0}, 3, fg::Dash::solid});
  std::vector<std::uint32_t> want(37 * 11);
  for (int r = 0; r < 11; ++r)
    for (int k = 0; k < 37; ++k)
      want[std::size_t(r * 37 + k)] =
          c.data()[std::size_t(r) * std::size_t(c.stride()) + std::size_t(k)] &
          0xffffff;
  const std::string png = c.finish();
  ASSERT_EQ(png.compare(0, 8, "\x89PNG\r\n\x1a\n"), 0);
  int w = 0, h = 0;
  EXPECT_EQ(readPng(png, w, h), want);
  EXPECT_EQ(w, 37);
  EXPECT_EQ(h, 11);
}

TEST(Svg, IsCairosWithTheTextAsGlyphOutlines) {
  fg::Canvas c(fg::Format::svg, 200, 100, 96);
  c.clip(0, 0, 100, 100);
  c.text("a<b & c>d", 10, 10, 12, {}, fg::HAlign::left, fg::VAlign::top);
  c.text("x_e [m]", 10, 50, 12, {}, fg::HAlign::centre, fg::VAlign::middle,
         true, true);
  c.unclip();
  const std::string s = c.finish();
  EXPECT_EQ(s.compare(0, 5, "<?xml"), 0);
  EXPECT_NE(s.find("width=\"150pt\" height=\"75pt\""), std::string::npos)
      << s.substr(0, 300);
  EXPECT_NE(s.find("<symbol"), std::string::npos);  // a glyph's outline
  EXPECT_EQ(s.find("a<b"), std::string::npos);      // no raw text
  EXPECT_NE(s.rfind("</svg>"), std::string::npos);
}

TEST(Svg, TheSamePageIsTheSameBytesWhateverWasDrawnBefore) {
  // cairo numbers its surfaces for the whole process ("surface215"): the
  // page's own names must not depend on how many pages came before.
  const auto page = [] {
    fg::Canvas c(fg::Format::svg, 120, 80, 96);
    std::vector<std::uint8_t> map(16, 0);
    c.greyImage(map, 4, 4, 10, 10, 40, 40, true);
    c.text("t = 1 s", 60, 40, 12, {}, fg::HAlign::centre, fg::VAlign::middle);
    return c.finish();
  };
  const std::string a = page();
  for (int k = 0; k < 5; ++k) fg::Canvas other(fg::Format::pixels, 8, 8);
  const std::string b = page();
  EXPECT_TRUE(a == b);
  EXPECT_NE(a.find("id=\"surface1\""), std::string::npos);
}

TEST(Pdf, IsCompleteWithoutATimeOfItsOwn) {
  std::string a, b;
  for (std::string* s : {&a, &b}) {
    fg::Canvas c(fg::Format::pdf, 300, 200, 96);
    c.text("θ_e [rad]", 20, 20, 16, {}, fg::HAlign::left, fg::VAlign::top,
           false, true);
    c.polyline({{0, 0}, {100, 50}, {200, 10}},
               {{1, 0, 0}, 1.5, fg::Dash::dashed});
    *s = c.finish();
  }
  EXPECT_EQ(a.compare(0, 5, "%PDF-"), 0);
  EXPECT_NE(a.rfind("%%EOF"), std::string::npos);
  EXPECT_EQ(a, b);  // same page, same bytes
  EXPECT_NE(a.find("/MediaBox [ 0 0 225 150 ]"), std::string::npos);
}

namespace {
/// Everything a page can draw: grid lines, a map over them (white left out),
/// clipped dashed curves, markers, a circle, an arrow, text (rich and
/// upright).
void scene(fg::Canvas& c) {
  const fg::Rgb red{0.8, 0.1, 0.1}, blue{0.1, 0.3, 0.8}, grey{0.6, 0.6, 0.6};
  for (int x = 40; x < 400; x += 40)
    c.segment({double(x), 20}, {double(x), 280}, {grey, 1, fg::Dash::solid});
  std::vector<std::uint8_t> map(40 * 30, 255);
  for (int r = 5; r < 20; ++r)
    for (int k = 5; k < 15; ++k) map[std::size_t(r * 40 + k)] = 0;
  for (int r = 20; r < 30; ++r)
    for (int k = 20; k < 40; ++k) map[std::size_t(r * 40 + k)] = 205;
  c.greyImage(map, 40, 30, 200, 150, 160, 120, true);
  c.clip(20, 20, 360, 260);
  std::vector<fg::Pt> wave;
  for (int k = 0; k <= 200; ++k)
    wave.push_back({10 + 2.0 * k, 80 + 40 * std::sin(k * 0.08)});
  c.curve(wave, {red, 2, fg::Dash::dashed});
  c.polyline({{20, 260}, {200, 140}, {380, 250}}, {blue, 3, fg::Dash::dotted});
  c.unclip();
  int k = 0;
  for (fg::Marker m :
       {fg::Marker::plus, fg::Marker::square, fg::Marker::circle_open,
        fg::Marker::triangle, fg::Marker::diamond_open, fg::Marker::pentagon})
    c.marker({60.0 + 50 * k++, 200}, m, 14, blue, 1.5);
  c.circle({100, 140}, 25, {red, 2, fg::Dash::solid});
  c.arrow({100, 140}, {170, 110}, {red, 2, fg::Dash::solid}, 12);
  c.fillRect(300, 30, 60, 20, blue);
  c.strokeRect(295, 25, 70, 30, {{0, 0, 0}, 1, fg::Dash::solid});
  c.text("Tracking errors θ_e", 200, 12, 14, {}, fg::HAlign::centre,
         fg::VAlign::middle, false, true);
  c.text("|e| [m] 10^{-3}", 12, 150, 13, {}, fg::HAlign::centre,
         fg::VAlign::middle, true, true);
  c.text("±0.22 m/s", 380, 290, 12, red, fg::HAlign::right, fg::VAlign::bottom);
}

/// A binary PPM (P6) file's pixels as 0x00RRGGBB; empty if it is not one.
std::vector<std::uint32_t> readPpm(const std::string& s, int& w, int& h) {
  std::size_t i = 0;
  const auto token = [&] {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    std::string t;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i])))
      t += s[i++];
    return t;
  };
  if (token() != "P6") return {};
  w = std::stoi(token());
  h = std::stoi(token());
  if (token() != "255") return {};
  ++i;
  std::vector<std::uint32_t> px;
  for (; i + 2 < s.size() + 0 && px.size() < std::size_t(w) * h; i += 3)
    px.push_back(std::uint32_t(std::uint8_t(s[i])) << 16 |
                 std::uint32_t(std::uint8_t(s[i + 1])) << 8 |
                 std::uint8_t(s[i + 2]));
  return px;
}

double luma(std::uint32_t v) {
  return 0.299 * ((v >> 16) & 255) + 0.587 * ((v >> 8) & 255) +
         0.114 * (v & 255);
}
}  // namespace

TEST(Pdf, RendersAsThePngOfTheSameDrawing) {
  ASSERT_TRUE(formsim::test::onPath("pdftoppm"))
      << "poppler-utils renders the PDF (scripts/install-deps.sh)";
  const int W = 400, H = 300;
  fg::Canvas png(fg::Format::png, W, H, 96), pdf(fg::Format::pdf, W, H, 96);
  scene(png);
  scene(pdf);
  const auto dir = formsim::test::scratch("pdf_render");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "page.pdf", std::ios::binary);
    f << pdf.finish();
  }
  const auto r =
      formsim::test::run({"pdftoppm", "-r", "96", "-singlefile",
                          (dir / "page.pdf").string(), (dir / "page").string()},
                         "pdf_render_run");
  ASSERT_EQ(r.code, 0) << r.err;
  int w = 0, h = 0;
  const auto got = readPpm(formsim::test::slurp(dir / "page.ppm"), w, h);
  ASSERT_EQ(w, W);
  ASSERT_EQ(h, H);
  ASSERT_EQ(got.size(), std::size_t(W) * H);
  // Block by block (10 x 10 px) the same ink: text, shapes and the map
  // where the PNG has them (anti-aliasing differs a little).
  const std::uint32_t* want = png.data();
  const int stride = png.stride();
  double worst = 0, all = 0;
  for (int by = 0; by < H; by += 10)
    for (int bx = 0; bx < W; bx += 10) {
      double a = 0, b = 0;
      for (int y = by; y < by + 10; ++y)
        for (int x = bx; x < bx + 10; ++x) {
          a += luma(want[std::size_t(y) * stride + x]);
          b += luma(got[std::size_t(y) * W + x]);
        }
      const double d = std::abs(a - b) / 100;
      worst = std::max(worst, d);
      all += d;
    }
  // (The worst block is upright text: poppler's glyph rasteriser and
  // cairo's anti-alias it differently, 20.6 measured.)
  EXPECT_LT(worst, 25) << "a 10 px block's mean grey differs by that much";
  EXPECT_LT(all / (W / 10 * H / 10), 3.0);  // 1 px lines: poppler snaps them
  // The map over the grid: its wall black, the grid line through its free
  // (left out) part still there, its unknown part grey.
  EXPECT_LT(luma(got[std::size_t(150 + 4 * 10) * W + 200 + 4 * 8]), 40);
  EXPECT_LT(luma(got[std::size_t(150 + 4 * 2) * W + 320]), 200);
  EXPECT_NEAR(luma(got[std::size_t(150 + 4 * 25) * W + 200 + 4 * 35]), 205, 8);
}

TEST(Pdf, EmbedsItsFontAndItsTextCanBeCopied) {
  ASSERT_TRUE(formsim::test::onPath("pdftotext"))
      << "poppler-utils reads the PDF (scripts/install-deps.sh)";
  fg::Canvas c(fg::Format::pdf, 400, 300, 96);
  scene(c);
  const std::string bytes = c.finish();
  EXPECT_NE(bytes.find("/FontFile2"), std::string::npos);
  EXPECT_NE(bytes.find("/ToUnicode"), std::string::npos);
  const auto dir = formsim::test::scratch("pdf_text");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "page.pdf", std::ios::binary);
    f << bytes;
  }
  const auto r = formsim::test::run(
      {"pdftotext", (dir / "page.pdf").string(), "-"}, "pdf_text_run");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* t : {"Tracking errors", "θ", "±0.22 m/s", "[m]"})
    EXPECT_NE(r.out.find(t), std::string::npos) << t << " in " << r.out;
  const auto f = formsim::test::run({"pdffonts", (dir / "page.pdf").string()},
                                    "pdf_fonts_run");
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NE(f.out.find("TrueType"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("yes yes yes"), std::string::npos) << f.out;  // emb
}

TEST(Key, ColumnsFitTheWidthGiven) {
  fg::Canvas c(fg::Format::pixels, 8, 8);
  std::vector<fg::KeyEntry> key;
  for (const char* t : {"leader", "follower_one", "follower_two", "f3", "start",
                        "end (footprint, heading)", "wall", "unknown"})
    key.push_back({t});
  fg::KeyStyle s;
  s.columns = int(key.size());
  const double all = fg::keySize(c, key, s).x;
  for (const double max_w : {0.9 * all, 0.5 * all, 0.3 * all}) {
    fg::KeyStyle fit = s;
    fit.columns = fg::fitKeyColumns(c, key, s, max_w);
    EXPECT_LT(fit.columns, s.columns);
    if (fit.columns > 1) EXPECT_LE(fg::keySize(c, key, fit).x, max_w);
    // One more column would not fit.
    fit.columns += 1;
    EXPECT_GT(fg::keySize(c, key, fit).x, max_w);
  }
  EXPECT_EQ(fg::fitKeyColumns(c, key, s, 2 * all), s.columns);
}

TEST(Figure, OneDescriptionDrawsAlikeOnEveryPage) {
  // A panel with everything a description holds, drawn as pixels, PNG and
  // PDF: the PNG is the pixels; the PDF has its texts.
  fg::Figure f;
  f.w = 400;
  f.h = 240;
  fg::Panel p;
  p.area = {50, 30, 250, 200};
  p.x = {0, 10, false, "x [m]"};
  p.y = {-1, 1, false, "y [m]"};
  auto map = std::make_shared<fg::GreyMap>();
  map->w = map->h = 2;
  map->px = {0, 255, 255, 205};
  p.map = map;
  p.series.push_back({{0, 5, 10},
                      {0, 0.5, -0.5},
                      {{0.8, 0.1, 0.1}, 2},
                      fg::Marker::square,
                      6,
                      1,
                      0});
  p.rules.push_back({false, 0.25, {{0.4, 0.4, 0.4}, 1, fg::Dash::dotted}});
  p.segments.push_back({1, -0.5, 3, -0.5, {{0, 0, 1}, 1}});
  p.circles.push_back({5, 0, 0.5, {{0, 0, 0}, 1}});
  p.arrows.push_back({5, 0, 7, 0.3, {{0, 0, 0}, 1}, 6});
  p.marks.push_back({8, 0.8, fg::Marker::cross, 8, {0, 0.5, 0}, 1.5});
  fg::Note n;
  n.y = 0.25;
  n.dx = -4;
  n.text = "threshold 0.25";
  n.h = fg::HAlign::right;
  p.notes.push_back(n);
  f.panels.push_back(p);
  f.texts.push_back({160, 12, "A figure", 12, {}});
  f.key.push_back({"curve"});
  f.key_at = {255, 30};
  fg::Canvas px(fg::Format::pixels, f.w, f.h);
  fg::draw(f, px);
  int w = 0, h = 0;
  const auto png = readPng(fg::render(f, fg::Format::png), w, h);
  ASSERT_EQ(png.size(), std::size_t(f.w) * std::size_t(f.h));
  std::size_t differ = 0, ink = 0;
  for (int r = 0; r < f.h; ++r)
    for (int k = 0; k < f.w; ++k) {
      const std::uint32_t a =
          px.data()[std::size_t(r) * std::size_t(px.stride()) + k] & 0xffffff;
      differ += a != png[std::size_t(r) * std::size_t(f.w) + k];
      ink += a != 0xffffff;
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(ink, 2000u);  // the map's wall quarter alone is 8 500 px
  ASSERT_TRUE(formsim::test::onPath("pdftotext"));
  const auto dir = formsim::test::scratch("figure_pdf");
  std::filesystem::create_directories(dir);
  {
    std::ofstream o(dir / "f.pdf", std::ios::binary);
    o << fg::render(f, fg::Format::pdf);
  }
  const auto r = formsim::test::run(
      {"pdftotext", (dir / "f.pdf").string(), "-"}, "figure_pdf_text");
  for (const char* t : {"A figure", "threshold 0.25", "curve", "x [m]"})
    EXPECT_NE(r.out.find(t), std::string::npos) << t << " in " << r.out;
}
