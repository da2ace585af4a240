#include "formsim/figure/gif.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

namespace formsim::figure {

namespace {

/// LZW codes packed LSB first into 255-byte sub-blocks.
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void put(unsigned code, unsigned bits) {
    acc_ |= static_cast<std::uint64_t>(code) << n_;
    n_ += bits;
    while (n_ >= 8) {
      byte(static_cast<unsigned char>(acc_ & 255));
      acc_ >>= 8;
      n_ -= 8;
    }
  }
  void end() {
    if (n_ > 0) byte(static_cast<unsigned char>(acc_ & 255));
    acc_ = 0;
    n_ = 0;
    flushBlock();
    out_ += '\0';  // block terminator
  }

 private:
  void byte(unsigned char b) {
    block_[len_++] = static_cast<char>(b);
    if (len_ == 255) flushBlock();
  }
  void flushBlock() {
    if (!len_) return;
    out_ += static_cast<char>(len_);
    out_.append(block_, len_);
    len_ = 0;
  }
  std::string& out_;
  std::uint64_t acc_ = 0;
  unsigned n_ = 0;
  char block_[255];
  std::size_t len_ = 0;
};

constexpr unsigned kSlotBits = 14, kSlots = 1u << kSlotBits;

void le16(std::string& s, int v) {
  s += static_cast<char>(v & 255);
  s += static_cast<char>((v >> 8) & 255);
}

}  // namespace

struct GifWriter::Impl {
  int w = 0, h = 0, delay = 8;
  std::string header;                 // up to the first frame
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
  std::string& o = m.header;
  o = "GIF89a";
  le16(o, w);
  le16(o, h);
  o += static_cast<char>(0xf7);  // global table of 2^(7+1) colours
  o += '\0';                     // background colour
  o += '\0';                     // aspect
  o.append(reinterpret_cast<const char*>(m.palette.data()), 768);
  o += "\x21\xff\x0bNETSCAPE2.0\x03\x01";
  le16(o, 0);  // loops: forever
  o += '\0';
}

GifWriter::~GifWriter() = default;

namespace {

/// A 0x00RRGGBB pixel's 15-bit colour cell.
std::size_t cell(std::uint32_t v) {
  return ((v >> 19) & 31) << 10 | ((v >> 11) & 31) << 5 | ((v >> 3) & 31);
}

/// One frame's bytes: graphic control (shown `delay`, then left in place,
/// no transparency), a full w x h image at (0, 0) without a local colour
/// table, its indices (`src`, npx of them) LZW-coded.
/// The pixels are rows of `w` (`stride` apart) of palette indices
/// (uint8_t) or of 0x00RRGGBB colours, `index` giving a pixel's palette
/// index (called once per run of one value).
template <class Pixel, class Index>
std::string frameBytes(int w, int h, int delay, const Pixel* px,
                       std::size_t stride, Index index) {
  const std::size_t npx = std::size_t(w) * std::size_t(h);
  // The string table: (prefix code, byte) -> code, open addressing in
  // 2^14 slots of (prefix << 8 | byte) + 1 << 12 | code (0: empty), small
  // enough to stay in the cache.
  std::vector<std::uint32_t> dict(kSlots, 0);
  std::string o;
  o.reserve(npx / 8);
  o += "\x21\xf9\x04\x04";
  le16(o, delay);
  o += '\0';
  o += '\0';
  o += '\x2c';
  le16(o, 0);
  le16(o, 0);
  le16(o, w);
  le16(o, h);
  o += '\0';
  // LZW, 8-bit codes: clear 256, end 257, new codes from 258 up to 4095,
  // each code as wide as the decoder's next code needs.
  o += '\x08';
  BitWriter bw(o);
  constexpr unsigned kClear = 256, kEnd = 257;
  unsigned size = 9, next = 258;
  // The frame's most common colour (its background) has a direct table:
  // (prefix, background) -> code, 0: none; most pixels take that path.
  std::size_t count[256] = {};
  for (std::size_t k = 0; k < npx; k += 61)
    ++count[index(px[(k / std::size_t(w)) * stride + k % std::size_t(w)])];
  const unsigned bg =
      static_cast<unsigned>(std::max_element(count, count + 256) - count);
  std::vector<std::uint16_t> with_bg(4096, 0);
  // A run of one colour c is coded apart: c^2, c^3, ... enter the table
  // in that order (c^(L+1) only after c^L was written), so c's runs have
  // the codes of lengths 1 (c itself) to 1 + runs[c].size(). A string that
  // is a run goes on through as many equal pixels as that allows at once,
  // to the code LZW would have reached one pixel at a time.
  std::vector<std::uint16_t> runs[256];
  const auto newTable = [&dict, &with_bg, &runs] {
    std::fill(dict.begin(), dict.end(), 0);
    std::fill(with_bg.begin(), with_bg.end(), 0);
    for (auto& r : runs) r.clear();
  };
  newTable();
  bw.put(kClear, size);
  Pixel last = px[0];
  unsigned last_index = index(last), prefix = last_index;
  // The string so far, when it is a run: its colour and length (0: not).
  unsigned run_c = last_index, run_len = 1;
  // Writes the string's code and gives the next code to the string plus
  // one pixel (`add`), or starts a new table when it is full; the new
  // string is that pixel, c.
  const auto emit = [&](unsigned c, auto add) {
    bw.put(prefix, size);
    if (next < 4096) {
      add(next);
      if (next == (1u << size) && size < 12) ++size;
      ++next;
    } else {
      bw.put(kClear, size);
      newTable();
      size = 9;
      next = 258;
    }
    prefix = c;
    run_c = c;
    run_len = 1;
  };
  for (std::size_t r = 0; r < std::size_t(h); ++r) {
    const Pixel* row = px + r * stride;
    for (std::size_t x = r ? 0 : 1; x < std::size_t(w); ++x) {
      if (row[x] != last) {
        last = row[x];
        last_index = index(last);
      }
      const unsigned c = last_index;
      if (run_len && c == run_c) {
        // The run's longest code reaches `room` more pixels: take the
        // pixels equal to this one up to that (and the row's end).
        std::vector<std::uint16_t>& codes = runs[c];
        const std::size_t room = 1 + codes.size() - run_len,
                          end = std::min(std::size_t(w), x + room + 1);
        std::size_t k = x + 1;
        while (k < end && row[k] == last) ++k;
        if (k - x <= room) {
          run_len += unsigned(k - x);
          prefix = codes[run_len - 2];
          x = k - 1;
          continue;
        }
        // One pixel past the longest run in the table: that run is
        // written and one pixel longer is the next code.
        x += room;
        run_len += unsigned(room);
        if (run_len > 1) prefix = codes[run_len - 2];
        emit(c, [&codes](unsigned code) {
          codes.push_back(static_cast<std::uint16_t>(code));
        });
        continue;
      }
      // The string prefix + c: its code if known, else where it goes.
      if (c == bg) {
        if (const unsigned code = with_bg[prefix]) {
          prefix = code;
          run_len = 0;
          continue;
        }
        emit(c, [&](unsigned code) {
          with_bg[prefix] = static_cast<std::uint16_t>(code);
        });
        continue;
      }
      const std::uint32_t key = (prefix << 8 | c) + 1;
      std::uint32_t slot = (key * 2654435761u) >> (32 - kSlotBits);
      bool found = false;
      while (dict[slot]) {
        if ((dict[slot] >> 12) == key) {
          prefix = dict[slot] & 4095;
          found = true;
          break;
        }
        slot = (slot + 1) & (kSlots - 1);
      }
      if (found) {
        run_len = 0;
        continue;
      }
      emit(c, [&](unsigned code) { dict[slot] = key << 12 | code; });
    }
  }
  bw.put(prefix, size);
  // The decoder adds an entry on reading that last code and widens its
  // codes as it would for the encoder's next entry: the end code is read
  // that wide.
  if (next < 4096 && next == (1u << size) && size < 12) ++size;
  bw.put(kEnd, size);
  bw.end();
  return o;
}

}  // namespace

std::string GifWriter::encode(const std::vector<std::uint8_t>& rgb) const {
  const Impl& m = *impl_;
  const std::size_t npx = std::size_t(m.w) * std::size_t(m.h);
  if (rgb.size() < npx * 3)
    throw std::invalid_argument("GifWriter::encode: frame of the wrong size");
  std::vector<std::uint8_t> idx(npx);
  const std::uint8_t* p = rgb.data();
  for (std::size_t k = 0; k < npx; ++k, p += 3)
    idx[k] = static_cast<std::uint8_t>(
        m.index(std::size_t((p[0] >> 3) << 10 | (p[1] >> 3) << 5 | p[2] >> 3)));
  return frameBytes(m.w, m.h, m.delay, idx.data(), std::size_t(m.w),
                    [](std::uint8_t i) { return unsigned(i); });
}

std::string GifWriter::encode(const Canvas& page) const {
  const Impl& m = *impl_;
  const std::uint32_t* px = page.data();
  if (!px || page.width() != m.w || page.height() != m.h)
    throw std::invalid_argument("GifWriter::encode: not a page of its size");
  return frameBytes(m.w, m.h, m.delay, px, std::size_t(page.stride()),
                    [&m](std::uint32_t v) { return m.index(cell(v)); });
}

std::string GifWriter::file(const std::vector<std::string>& frames) const {
  std::size_t n = impl_->header.size() + 1;
  for (const auto& f : frames) n += f.size();
  std::string out;
  out.reserve(n);
  out = impl_->header;
  for (const auto& f : frames) out += f;
  out += '\x3b';  // trailer
  return out;
}

}  // namespace formsim::figure
