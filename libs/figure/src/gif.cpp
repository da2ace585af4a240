#include "formsim/figure/gif.h"

#include <gif_lib.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

namespace formsim::figure {

struct GifWriter::Impl {
  int w = 0, h = 0, delay = 8;
  std::vector<std::uint8_t> palette;  // 256 x RGB
  /// 15-bit RGB -> palette index, filled as the frames meet each colour
  /// (kUnknown: not yet); threads that meet one at once store the same.
  static constexpr std::uint16_t kUnknown = 0xffff;
  mutable std::unique_ptr<std::atomic<std::uint16_t>[]> lut;

  /// The nearest palette colour of a 15-bit cell (weighted RGB distance,
  /// the first of equals).
  std::uint8_t nearest(std::size_t cell) const {
    const int R = int(cell >> 10 & 31) * 8 + 4, G = int(cell >> 5 & 31) * 8 + 4,
              B = int(cell & 31) * 8 + 4;
    int best = 0;
    long bd = -1;
    for (int i = 0; i < 256; ++i) {
      const long dr = R - palette[3 * i], dg = G - palette[3 * i + 1],
                 db = B - palette[3 * i + 2];
      const long d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
      if (bd < 0 || d < bd) {
        bd = d;
        best = i;
      }
    }
    return static_cast<std::uint8_t>(best);
  }
  unsigned index(std::size_t cell) const {
    std::uint16_t v = lut[cell].load(std::memory_order_relaxed);
    if (v == kUnknown) {
      v = nearest(cell);
      lut[cell].store(v, std::memory_order_relaxed);
    }
    return v;
  }
};

GifWriter::GifWriter(int w, int h, int delay_cs,
                     const std::vector<Rgb>& colours)
    : impl_(std::make_unique<Impl>()) {
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
    throw std::invalid_argument("GifWriter: bad size");
  Impl& m = *impl_;
  m.w = w;
  m.h = h;
  m.delay = std::clamp(delay_cs, 0, 65535);
  const auto byte = [](double v) {
    return static_cast<std::uint8_t>(
        std::lround(std::clamp(v, 0.0, 1.0) * 255));
  };
  std::size_t n = 0;
  const auto add = [&](double r, double g, double b) {
    if (n == 256) return;
    m.palette.push_back(byte(r));
    m.palette.push_back(byte(g));
    m.palette.push_back(byte(b));
    ++n;
  };
  const std::size_t own = std::min<std::size_t>(32, colours.size());
  for (std::size_t i = 0; i < own; ++i)
    add(colours[i].r, colours[i].g, colours[i].b);
  // Anti-aliased edges: each colour blended with white.
  for (std::size_t i = 0; i < own; ++i)
    for (int k = 1; k <= 5; ++k) {
      const double t = k / 6.0;
      const Rgb& c = colours[i];
      add(c.r + (1 - c.r) * t, c.g + (1 - c.g) * t, c.b + (1 - c.b) * t);
    }
  const std::size_t greys = 256 - n;
  for (std::size_t k = 0; k < greys; ++k) {
    const double v = greys > 1 ? double(k) / double(greys - 1) : 1.0;
    add(v, v, v);
  }
  m.lut = std::make_unique<std::atomic<std::uint16_t>[]>(32768);
  for (std::size_t k = 0; k < 32768; ++k) m.lut[k] = Impl::kUnknown;
  // The palette's own colours map to themselves, the first of those
  // sharing a 15-bit cell winning: a figure's exact colours stay exact.
  for (std::size_t i = 256; i-- > 0;)
    m.lut[std::size_t(
        (m.palette[3 * i] >> 3) << 10 | (m.palette[3 * i + 1] >> 3) << 5 |
        m.palette[3 * i + 2] >> 3)] = static_cast<std::uint16_t>(i);
  // Header, logical screen with the global colour table, loop forever.
}

GifWriter::~GifWriter() = default;

namespace {

std::size_t cell(std::uint32_t v) {
  return ((v >> 19) & 31) << 10 | ((v >> 11) & 31) << 5 | ((v >> 3) & 31);
}

int appendBytes(GifFileType* g, const GifByteType* data, int n) {
  static_cast<std::string*>(g->UserData)
      ->append(reinterpret_cast<const char*>(data), std::size_t(n));
  return n;
}

/// giflib's calls, each failure an exception naming the step.
void gifCheck(int rc, GifFileType* g, const char* what) {
  if (rc == GIF_OK) return;
  throw std::runtime_error(std::string("giflib: ") + what + ": " +
                           GifErrorString(g ? g->Error : 0));
}

/// A giflib file writer appending to a string, closed on every way out.
class GifFile {
 public:
  explicit GifFile(std::string& out) {
    int err = 0;
    g_ = EGifOpen(&out, appendBytes, &err);
    if (!g_)
      throw std::runtime_error(std::string("giflib: cannot open: ") +
                               GifErrorString(err));
    EGifSetGifVersion(g_, true);  // GIF89a: delays and looping
  }
  ~GifFile() {
    if (g_) EGifCloseFile(g_, nullptr);
  }
  GifFile(const GifFile&) = delete;
  GifFile& operator=(const GifFile&) = delete;
  GifFileType* get() { return g_; }
  void close() {
    int err = 0;
    GifFileType* g = g_;
    g_ = nullptr;
    if (EGifCloseFile(g, &err) != GIF_OK)
      throw std::runtime_error(std::string("giflib: cannot finish: ") +
                               GifErrorString(err));
  }

 private:
  GifFileType* g_ = nullptr;
};

/// The screen with its global palette (256 colours) and the NETSCAPE2.0
/// block that loops the animation forever.
void putScreen(GifFileType* g, int w, int h,
               const std::vector<std::uint8_t>& palette) {
  std::vector<GifColorType> colours(256);
  for (std::size_t i = 0; i < 256; ++i)
    colours[i] = {palette[3 * i], palette[3 * i + 1], palette[3 * i + 2]};
  ColorMapObject* map = GifMakeMapObject(256, colours.data());
  if (!map) throw std::runtime_error("giflib: cannot make the palette");
  const int rc = EGifPutScreenDesc(g, w, h, 8, 0, map);
  GifFreeMapObject(map);
  gifCheck(rc, g, "screen");
  static const char app[] = "NETSCAPE2.0";
  const GifByteType loop[3] = {1, 0, 0};  // sub-block 1: loop count 0
  gifCheck(EGifPutExtensionLeader(g, APPLICATION_EXT_FUNC_CODE), g, "loop");
  gifCheck(EGifPutExtensionBlock(g, 11, app), g, "loop");
  gifCheck(EGifPutExtensionBlock(g, 3, loop), g, "loop");
  gifCheck(EGifPutExtensionTrailer(g), g, "loop");
}

/// One full frame of palette indices, shown `delay` hundredths of a second.
void putFrame(GifFileType* g, int w, int h, int delay, const std::string& idx) {
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  gifCheck(EGifPutExtension(g, GRAPHICS_EXT_FUNC_CODE, 4, ext), g, "frame");
  gifCheck(EGifPutImageDesc(g, 0, 0, w, h, false, nullptr), g, "frame");
  auto* px = reinterpret_cast<GifPixelType*>(const_cast<char*>(idx.data()));
  for (int r = 0; r < h; ++r)
    gifCheck(EGifPutLine(g, px + std::size_t(r) * std::size_t(w), w), g,
             "frame");
}

}  // namespace

std::string GifWriter::encode(const std::vector<std::uint8_t>& rgb) const {
  const Impl& m = *impl_;
  const std::size_t npx = std::size_t(m.w) * std::size_t(m.h);
  if (rgb.size() < npx * 3)
    throw std::invalid_argument("GifWriter::encode: frame of the wrong size");
  std::string idx(npx, '\0');
  const std::uint8_t* p = rgb.data();
  for (std::size_t k = 0; k < npx; ++k, p += 3)
    idx[k] = static_cast<char>(
        m.index(std::size_t((p[0] >> 3) << 10 | (p[1] >> 3) << 5 | p[2] >> 3)));
  return idx;
}

std::string GifWriter::encode(const Canvas& page) const {
  const Impl& m = *impl_;
  const std::uint32_t* px = page.data();
  if (!px || page.width() != m.w || page.height() != m.h)
    throw std::invalid_argument("GifWriter::encode: not a page of its size");
  std::string idx(std::size_t(m.w) * std::size_t(m.h), '\0');
  const auto stride = std::size_t(page.stride());
  for (std::size_t r = 0; r < std::size_t(m.h); ++r)
    for (std::size_t c = 0; c < std::size_t(m.w); ++c)
      idx[r * std::size_t(m.w) + c] =
          static_cast<char>(m.index(cell(px[r * stride + c])));
  return idx;
}

std::string GifWriter::file(const std::vector<std::string>& frames) const {
  const Impl& m = *impl_;
  const std::size_t npx = std::size_t(m.w) * std::size_t(m.h);
  for (const auto& f : frames)
    if (f.size() != npx)
      throw std::invalid_argument("GifWriter::file: a frame of another size");
  std::string out;
  GifFile g(out);
  putScreen(g.get(), m.w, m.h, m.palette);
  for (const auto& f : frames) putFrame(g.get(), m.w, m.h, m.delay, f);
  g.close();
  return out;
}

}  // namespace formsim::figure
