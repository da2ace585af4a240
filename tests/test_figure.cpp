// libs/figure on its own: ticks, the GIF encoder (decoded by giflib), PNG
// bytes, SVG and PDF pages.
#include <gif_lib.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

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
#include "formsim/figure/gif.h"
#include "numbers.h"      // libs/figure/src: the PDF's and SVG's numbers
#include "rle_deflate.h"  // libs/figure/src: the PNGs' deflate
#include "test_util.h"
#include "truetype.h"  // libs/figure/src: the PDF's font reader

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
/// A frame's LZW data as the plainest greedy LZW writes it (a map from
/// (prefix, index) to code, a clear code first and whenever the 4096 codes
/// are taken), in 255-byte sub-blocks: what GifWriter must write.
std::string plainLzw(const std::vector<std::uint8_t>& idx) {
  std::string out, block;
  std::uint64_t acc = 0;
  unsigned n = 0, size = 9, next = 258;
  const auto put = [&](unsigned code) {
    acc |= std::uint64_t(code) << n;
    for (n += size; n >= 8; n -= 8, acc >>= 8) {
      block += char(acc & 255);
      if (block.size() == 255) out += char(255) + block, block.clear();
    }
  };
  std::map<std::pair<unsigned, unsigned>, unsigned> table;
  put(256);
  unsigned prefix = idx[0];
  for (std::size_t k = 1; k < idx.size(); ++k) {
    const auto it = table.find({prefix, idx[k]});
    if (it != table.end()) {
      prefix = it->second;
      continue;
    }
    put(prefix);
    if (next < 4096) {
      table[{prefix, idx[k]}] = next;
      if (next == (1u << size) && size < 12) ++size;
      ++next;
    } else {
      put(256);
      table.clear();
      size = 9;
      next = 258;
    }
    prefix = idx[k];
  }
  put(prefix);
  if (next < 4096 && next == (1u << size) && size < 12) ++size;
  put(257);
  if (n) block += char(acc & 255);
  if (!block.empty()) out += char(block.size()) + block;
  return out + '\0';
}
}  // namespace

TEST(Gif, RunsCodeAsPlainLzwDoes) {
  // Runs of every length (longer than any run code yet, through table
  // resets, across rows), with noise between them, and runs of two pixel
  // values that fall on one palette colour: the codes must be plain LZW's,
  // bit for bit.
  const std::vector<fg::Rgb> own{{1, 1, 1}, {0, 0, 0}, {0.84, 0.15, 0.16}};
  const int W = 97, H = 211;
  std::mt19937 rng(11);
  std::vector<std::uint8_t> rgb;
  const auto px = [&](std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    rgb.insert(rgb.end(), {r, g, b});
  };
  while (rgb.size() < std::size_t(W) * H * 3) {
    const unsigned kind = rng() % 4, len = rng() % 700;
    for (unsigned k = 0; k < len; ++k) {
      if (kind == 0) px(255, 255, 255);
      if (kind == 1) k % 2 ? px(255, 255, 255) : px(250, 250, 250);
      if (kind == 2) px(214, 38, 41);
      if (kind == 3) px(rng() % 256, rng() % 256, rng() % 256);
    }
  }
  rgb.resize(std::size_t(W) * H * 3);
  const fg::GifWriter g(W, H, 8, own);
  const std::string frame = g.encode(rgb);
  int w = 0, h = 0;
  const auto got = decode(g.file({frame}), w, h);
  ASSERT_EQ(got.size(), 1u);
  const std::string want(got[0].begin(), got[0].end());
  // The frame: graphic control (8 bytes), image descriptor (10), the code
  // size (1), then the LZW data.
  ASSERT_GT(frame.size(), 19u);
  EXPECT_TRUE(frame.substr(19) ==
              plainLzw(std::vector<std::uint8_t>(want.begin(), want.end())));
  // And a frame of one colour: one long run, table never full.
  const std::vector<std::uint8_t> flat(std::size_t(W) * H * 3, 0);
  const std::string f2 = g.encode(flat);
  EXPECT_TRUE(f2.substr(19) ==
              plainLzw(std::vector<std::uint8_t>(std::size_t(W) * H, 1)));
}

TEST(Numbers, TwoDecimalsAsToCharsWritesThem) {
  // Random values of every size and sign, halfway points (exact ones such
  // as 0.125 and those a product by 100 lands near), negative zero and
  // small negatives ("-0.00"), integers, huge values.
  std::vector<double> vs{0.0,   -0.0,          0.125,  -0.125, 0.375,
                         2.675, 1.005,         -1.005, 0.004,  -0.004,
                         0.005, -0.005,        99.995, 1e15,   -1e15,
                         1e17,  123456789.125, 1e-300, 7.0,    -12.5};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200000; ++k)
    vs.push_back(u(rng) * std::pow(10.0, double(k % 17) - 3));
  for (int k = 0; k < 20000; ++k)  // near halfway points
    vs.push_back((double(k) + 0.5) / 100 * (k % 2 ? 1 : -1));
  std::size_t bad = 0;
  for (double v : vs) {
    char a[64], b[64];
    const auto r =
        std::to_chars(a, a + sizeof a, v, std::chars_format::fixed, 2);
    const std::string want(a, r.ptr);
    const std::string got(b, formsim::figure::detail::fixed2(b, v));
    if (got != want && bad++ < 5)
      ADD_FAILURE() << v << ": " << got << " against " << want;
  }
  EXPECT_EQ(bad, 0u);
}

TEST(Png, RoundTripsThroughZlib) {
  std::vector<std::uint8_t> rgb(37 * 11 * 3);
  for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = std::uint8_t(k * 7);
  const std::string png = fg::encodePngRgb(37, 11, rgb);
  ASSERT_EQ(png.compare(0, 8, "\x89PNG\r\n\x1a\n"), 0);
  // IDAT: rows after their filter byte (0 first, then 2: up).
  const auto p = png.find("IDAT");
  ASSERT_NE(p, std::string::npos);
  const auto u = [&](std::size_t i) { return unsigned(std::uint8_t(png[i])); };
  const std::size_t n =
      u(p - 4) << 24 | u(p - 3) << 16 | u(p - 2) << 8 | u(p - 1);
  std::vector<std::uint8_t> raw(11 * (37 * 3 + 1));
  uLongf len = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &len,
                       reinterpret_cast<const Bytef*>(png.data() + p + 4), n),
            Z_OK);
  std::vector<std::uint8_t> back;
  for (std::size_t r = 0; r < 11; ++r)
    for (std::size_t k = 0; k < 111; ++k) {
      const std::uint8_t v = raw[r * 112 + 1 + k];
      back.push_back(r ? std::uint8_t(v + back[(r - 1) * 111 + k]) : v);
    }
  EXPECT_EQ(back, rgb);
}

TEST(Svg, TextIsEscapedAndEveryGroupClosed) {
  fg::Canvas c(fg::Format::svg, 200, 100, 96);
  c.clip(0, 0, 100, 100);
  c.text("a<b & c>d", 10, 10, 12, {}, fg::HAlign::left, fg::VAlign::top);
  c.text("x_e [m]", 10, 50, 12, {}, fg::HAlign::centre, fg::VAlign::middle,
         true, true);
  const std::string s = c.finish();
  EXPECT_NE(s.find("a&lt;b &amp; c&gt;d"), std::string::npos);
  EXPECT_NE(s.find("rotate(-90)"), std::string::npos);
  EXPECT_NE(s.find(">e</tspan>"), std::string::npos);  // the subscript
  std::size_t open = 0, close = 0;
  for (std::size_t i = 0; (i = s.find("<g ", i)) != std::string::npos; ++i)
    ++open;
  for (std::size_t i = 0; (i = s.find("</g>", i)) != std::string::npos; ++i)
    ++close;
  EXPECT_EQ(open, close);
  EXPECT_EQ(s.substr(s.size() - 7), "</svg>\n");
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
/// Everything a page can draw: grid lines, a map multiplied over them,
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
  EXPECT_LT(worst, 20) << "a 10 px block's mean grey differs by that much";
  EXPECT_LT(all / (W / 10 * H / 10), 3.0);  // 1 px lines: poppler snaps them
  // The map multiplied: its wall black, the grid line through its free
  // part still there, its unknown part grey.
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
  EXPECT_NE(f.out.find("CID TrueType"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("yes yes yes"), std::string::npos) << f.out;  // emb
}

namespace {
const char* kDejaVu = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

TEST(TrueType, ReadsTheFontAndItsSubsetKeepsGlyphIdsAndAdvances) {
  const fg::detail::TrueTypeFont f(kDejaVu);
  const std::uint16_t a = f.glyph('A'), theta = f.glyph(0x3b8),
                      pm = f.glyph(0xb1);
  EXPECT_GT(a, 0);
  EXPECT_GT(theta, 0);
  EXPECT_GT(pm, 0);
  EXPECT_EQ(f.glyph(0x10ffff), 0);  // none: .notdef
  EXPECT_EQ(f.unitsPerEm(), 2048);
  EXPECT_GT(f.advance(a), 0);
  const std::string sub = f.subset({a, theta, pm});
  const auto dir = formsim::test::scratch("ttf_subset");
  std::filesystem::create_directories(dir);
  {
    std::ofstream o(dir / "sub.ttf", std::ios::binary);
    o << sub;
  }
  const fg::detail::TrueTypeFont s((dir / "sub.ttf").string());
  EXPECT_EQ(s.numGlyphs(), std::size_t(std::max({a, theta, pm})) + 1);
  for (std::uint32_t cp : {std::uint32_t('A'), 0x3b8u, 0xb1u}) {
    EXPECT_EQ(s.glyph(cp), f.glyph(cp)) << cp;
    EXPECT_EQ(s.advance(s.glyph(cp)), f.advance(f.glyph(cp))) << cp;
  }
  EXPECT_LT(sub.size(), 40000u);  // the outlines of three glyphs, not 750 KB
}

TEST(TrueType, ADamagedFontFileIsRefusedNotRead) {
  const std::string good = formsim::test::slurp(kDejaVu);
  ASSERT_GT(good.size(), 100000u);
  const auto dir = formsim::test::scratch("ttf_bad");
  std::filesystem::create_directories(dir);
  std::mt19937 rng(7);
  int refused = 0;
  for (int k = 0; k < 60; ++k) {
    std::string bad = good;
    if (k < 20) {
      bad.resize(std::size_t(k) * 37);  // cut short, the directory too
    } else if (k < 40) {
      bad.resize(good.size() * std::size_t(k - 19) / 21);
    } else {
      // Bytes of the table directory and the tables' headers changed.
      for (int n = 0; n < 8; ++n)
        bad[std::uniform_int_distribution<std::size_t>(0, 700)(rng)] =
            static_cast<char>(rng());
    }
    const auto p = dir / ("f" + std::to_string(k) + ".ttf");
    {
      std::ofstream o(p, std::ios::binary);
      o << bad;
    }
    try {
      const fg::detail::TrueTypeFont f(p.string());
      // Read anyway: every use stays inside the file.
      std::set<std::uint16_t> g;
      for (std::uint32_t cp = 32; cp < 400; cp += 7) g.insert(f.glyph(cp));
      for (std::uint16_t x : g) (void)f.advance(x);
      (void)f.subset(g);
    } catch (const std::runtime_error& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos)
          << e.what();
    }
  }
  EXPECT_GE(refused, 40);  // every cut one at least
}

TEST(PngDeflate, ZlibInflatesEveryKindOfInputToItself) {
  std::mt19937 rng(11);
  std::vector<std::string> inputs{"", std::string(1, 'a'), std::string(2, '\0'),
                                  std::string(1 << 20, '\0')};
  std::string noise(200000, '\0');  // literals only: many blocks
  for (char& c : noise) c = static_cast<char>(rng());
  inputs.push_back(noise);
  std::string pixels;  // a 3-byte pattern repeated, runs, noise, mixed
  for (int k = 0; k < 100000; ++k) {
    const int kind = (k / 997) % 4;
    const char v = static_cast<char>(rng());
    if (kind == 0) pixels += "\x10\x20\x30";
    if (kind == 1) pixels += std::string(3, '\0');
    if (kind == 2) pixels += std::string(3, v);
    if (kind == 3) pixels += {v, static_cast<char>(rng()), '\x7f'};
  }
  inputs.push_back(pixels);
  // Exactly a block's worth of literal tokens, then nothing.
  std::string exact(1 << 16, '\0');
  for (std::size_t k = 0; k < exact.size(); ++k)
    exact[k] = static_cast<char>(k % 2 ? 0x55 : 0xaa);
  inputs.push_back(exact);
  for (const std::string& in : inputs)
    for (unsigned bpp : {1u, 3u, 4u}) {
      const std::string z = fg::detail::rleZlib(in, bpp);
      std::string back(in.size() + 16, '\0');
      uLongf n = static_cast<uLongf>(back.size());
      ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(back.data()), &n,
                           reinterpret_cast<const Bytef*>(z.data()),
                           static_cast<uLong>(z.size())),
                Z_OK)
          << in.size() << " bytes, bpp " << bpp;
      back.resize(n);
      EXPECT_EQ(back, in) << in.size() << " bytes, bpp " << bpp;
    }
  // Runs cost little: a megabyte of zeros in a few kilobytes.
  EXPECT_LT(fg::detail::rleZlib(std::string(1 << 20, '\0'), 3).size(), 4096u);
}
