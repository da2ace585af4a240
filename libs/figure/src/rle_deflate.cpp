#include "rle_deflate.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <queue>
#include <stdexcept>
#include <vector>

namespace formsim::figure::detail {

namespace {

/// Bits packed LSB first, as deflate wants them.
class Bits {
 public:
  explicit Bits(std::string& out) : out_(out) {}
  void put(std::uint32_t v, unsigned n) {
    acc_ |= std::uint64_t(v) << fill_;
    fill_ += n;
    while (fill_ >= 8) {
      out_ += static_cast<char>(acc_ & 255);
      acc_ >>= 8;
      fill_ -= 8;
    }
  }
  void flush() {
    if (fill_ > 0) out_ += static_cast<char>(acc_ & 255);
    acc_ = 0;
    fill_ = 0;
  }

 private:
  std::string& out_;
  std::uint64_t acc_ = 0;
  unsigned fill_ = 0;
};

/// Huffman code lengths (at most `limit` bits) for the frequencies; a
/// complete code even for one or no used symbol.
std::vector<std::uint8_t> codeLengths(std::vector<std::uint32_t> freq,
                                      unsigned limit) {
  const std::size_t n = freq.size();
  std::vector<std::uint8_t> len(n, 0);
  std::vector<std::size_t> used;
  for (std::size_t s = 0; s < n; ++s)
    if (freq[s]) used.push_back(s);
  if (used.size() < 2) {
    // One symbol (or none): it and another, one bit each.
    const std::size_t a = used.empty() ? 0 : used[0];
    len[a] = 1;
    len[a == 0 ? 1 : 0] = 1;
    return len;
  }
  for (;;) {
    // Nodes: the leaves, then the merged ones; parent links give depths.
    std::vector<std::size_t> parent(2 * used.size(), 0);
    using Item = std::pair<std::uint64_t, std::size_t>;  // weight, node
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    for (std::size_t k = 0; k < used.size(); ++k) heap.push({freq[used[k]], k});
    std::size_t next = used.size();
    while (heap.size() > 1) {
      const Item a = heap.top();
      heap.pop();
      const Item b = heap.top();
      heap.pop();
      parent[a.second] = parent[b.second] = next;
      heap.push({a.first + b.first, next++});
    }
    const std::size_t root = next - 1;
    std::vector<unsigned> depth(next, 0);
    for (std::size_t k = root; k-- > 0;) depth[k] = depth[parent[k]] + 1;
    unsigned deepest = 0;
    for (std::size_t k = 0; k < used.size(); ++k)
      deepest = std::max(deepest, depth[k]);
    if (deepest <= limit) {
      for (std::size_t k = 0; k < used.size(); ++k)
        len[used[k]] = static_cast<std::uint8_t>(depth[k]);
      return len;
    }
    // Too deep: flatten the frequencies and build again.
    for (std::size_t s : used) freq[s] = (freq[s] >> 1) | 1;
  }
}

/// Canonical codes for the lengths, bit-reversed for LSB-first output.
std::vector<std::uint16_t> codes(const std::vector<std::uint8_t>& len) {
  unsigned count[16] = {}, next[16] = {};
  for (std::uint8_t l : len)
    if (l) ++count[l];
  unsigned code = 0;
  for (unsigned b = 1; b < 16; ++b) {
    code = (code + count[b - 1]) << 1;
    next[b] = code;
  }
  std::vector<std::uint16_t> out(len.size(), 0);
  for (std::size_t s = 0; s < len.size(); ++s) {
    const unsigned l = len[s];
    if (!l) continue;
    unsigned c = next[l]++, r = 0;
    for (unsigned k = 0; k < l; ++k, c >>= 1) r = r << 1 | (c & 1);
    out[s] = static_cast<std::uint16_t>(r);
  }
  return out;
}

/// Length 3..258 -> its symbol (257..285), extra bits and their value.
struct LengthCode {
  std::uint16_t symbol;
  std::uint8_t bits;
  std::uint16_t extra;
};

const std::array<LengthCode, 259>& lengthCodes() {
  static const std::array<LengthCode, 259> table = [] {
    std::array<LengthCode, 259> t{};
    const unsigned base[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                               15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                               67, 83, 99, 115, 131, 163, 195, 227, 258};
    const unsigned bits[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                               2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    for (unsigned c = 0; c < 29; ++c) {
      const unsigned hi = c == 28 ? 258 : base[c] + (1u << bits[c]) - 1;
      for (unsigned l = base[c]; l <= hi && l <= 258; ++l)
        t[l] = {static_cast<std::uint16_t>(257 + c),
                static_cast<std::uint8_t>(bits[c]),
                static_cast<std::uint16_t>(l - base[c])};
    }
    return t;
  }();
  return table;
}

/// A token: a literal byte (< 256) or a match, 1 << 31 | length << 8 |
/// distance code.
constexpr std::uint32_t kMatch = 1u << 31;

void block(Bits& bits, const std::vector<std::uint32_t>& tokens, bool last) {
  const auto& lc = lengthCodes();
  std::vector<std::uint32_t> lf(286, 0), df(30, 0);
  for (std::uint32_t t : tokens) {
    if (t & kMatch) {
      ++lf[lc[(t >> 8) & 511].symbol];
      ++df[t & 255];
    } else {
      ++lf[t];
    }
  }
  lf[256] = 1;  // end of block
  const auto ll = codeLengths(lf, 15), dl = codeLengths(df, 15);
  const auto lcode = codes(ll), dcode = codes(dl);
  std::size_t hlit = 286, hdist = 30;
  while (hlit > 257 && !ll[hlit - 1]) --hlit;
  while (hdist > 1 && !dl[hdist - 1]) --hdist;
  // The code lengths, run-length coded (16: repeat the last 3-6 times,
  // 17: 3-10 zeros, 18: 11-138 zeros).
  std::vector<std::uint8_t> seq(ll.begin(), ll.begin() + std::ptrdiff_t(hlit));
  seq.insert(seq.end(), dl.begin(), dl.begin() + std::ptrdiff_t(hdist));
  std::vector<std::pair<std::uint8_t, std::uint8_t>> rl;  // symbol, extra
  for (std::size_t i = 0; i < seq.size();) {
    std::size_t j = i;
    while (j < seq.size() && seq[j] == seq[i]) ++j;
    std::size_t run = j - i;
    if (seq[i] == 0) {
      while (run >= 11) {
        const std::size_t r = std::min<std::size_t>(run, 138);
        rl.push_back({18, static_cast<std::uint8_t>(r - 11)});
        run -= r;
      }
      if (run >= 3) {
        rl.push_back({17, static_cast<std::uint8_t>(run - 3)});
        run = 0;
      }
      while (run--) rl.push_back({0, 0});
    } else {
      rl.push_back({seq[i], 0});
      --run;
      while (run >= 3) {
        const std::size_t r = std::min<std::size_t>(run, 6);
        rl.push_back({16, static_cast<std::uint8_t>(r - 3)});
        run -= r;
      }
      while (run--) rl.push_back({seq[i], 0});
    }
    i = j;
  }
  std::vector<std::uint32_t> cf(19, 0);
  for (const auto& [s, e] : rl) ++cf[s];
  const auto cl = codeLengths(cf, 7);
  const auto ccode = codes(cl);
  static const unsigned order[19] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                     11, 4,  12, 3, 13, 2, 14, 1, 15};
  std::size_t hclen = 19;
  while (hclen > 4 && !cl[order[hclen - 1]]) --hclen;
  bits.put(last ? 1 : 0, 1);
  bits.put(2, 2);  // dynamic Huffman codes
  bits.put(static_cast<std::uint32_t>(hlit - 257), 5);
  bits.put(static_cast<std::uint32_t>(hdist - 1), 5);
  bits.put(static_cast<std::uint32_t>(hclen - 4), 4);
  for (std::size_t k = 0; k < hclen; ++k) bits.put(cl[order[k]], 3);
  for (const auto& [s, e] : rl) {
    bits.put(ccode[s], cl[s]);
    if (s == 16) bits.put(e, 2);
    if (s == 17) bits.put(e, 3);
    if (s == 18) bits.put(e, 7);
  }
  for (std::uint32_t t : tokens) {
    if (t & kMatch) {
      const LengthCode& c = lc[(t >> 8) & 511];
      bits.put(lcode[c.symbol], ll[c.symbol]);
      if (c.bits) bits.put(c.extra, c.bits);
      const unsigned d = t & 255;
      bits.put(dcode[d], dl[d]);  // distances 1..4: no extra bits
    } else {
      bits.put(lcode[t], ll[t]);
    }
  }
  bits.put(lcode[256], ll[256]);
}

}  // namespace

std::string rleZlib(const std::string& raw, unsigned bpp) {
  if (bpp < 1 || bpp > 4) throw std::invalid_argument("rleZlib: bpp 1 to 4");
  std::string out;
  out.reserve(raw.size() / 8 + 64);
  out += '\x78';  // deflate, 32 KiB window
  out += '\x01';  // fastest; (0x78 << 8 | 0x01) % 31 == 0
  Bits bits(out);
  const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
  const std::size_t n = raw.size();
  std::vector<std::uint32_t> tokens;
  tokens.reserve(1 << 16);
  const auto runFrom = [&](std::size_t i, std::size_t back) {
    // How many bytes from i repeat the bytes `back` before them (<= 258).
    const std::size_t end = std::min(n, i + 258);
    std::size_t k = i;
    for (; k + 8 <= end; k += 8) {  // 8 bytes at a time
      std::uint64_t a, b;
      std::memcpy(&a, p + k, 8);
      std::memcpy(&b, p + k - back, 8);
      if (a != b) break;
    }
    while (k < end && p[k] == p[k - back]) ++k;
    return k - i;
  };
  bool any = false;
  constexpr std::uint64_t kAdler = 65521;
  std::uint64_t s1 = 1, s2 = 0;
  unsigned since_mod = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t len = 0, dist = 0;
    if (i >= 1 && i + 2 < n && p[i] == p[i - 1] && p[i + 1] == p[i] &&
        p[i + 2] == p[i]) {
      len = runFrom(i, 1);
      dist = 1;
    }
    if (bpp > 1 && len < 258 && i >= bpp && i + 2 < n && p[i] == p[i - bpp] &&
        p[i + 1] == p[i + 1 - bpp] && p[i + 2] == p[i + 2 - bpp]) {
      const std::size_t l = runFrom(i, bpp);
      if (l > len) {
        len = l;
        dist = bpp;
      }
    }
    // The Adler-32 of what the token covers: a run of one byte in closed
    // form (a figure is mostly runs), else byte by byte.
    if (len >= 3) {
      tokens.push_back(kMatch | std::uint32_t(len) << 8 |
                       std::uint32_t(dist - 1));
      if (dist == 1) {
        const std::uint64_t v = p[i];
        s2 = (s2 + len * s1 + v * (len * (len + 1) / 2)) % kAdler;
        s1 = (s1 + len * v) % kAdler;
      } else {
        for (std::size_t k = i; k < i + len; ++k) {
          s1 += p[k];
          s2 += s1;
        }
        s1 %= kAdler;
        s2 %= kAdler;
      }
      i += len;
    } else {
      tokens.push_back(p[i]);
      s1 += p[i];
      s2 += s1;
      if (++since_mod == 4096) {
        s1 %= kAdler;
        s2 %= kAdler;
        since_mod = 0;
      }
      ++i;
    }
    if (tokens.size() == (1u << 16)) {
      block(bits, tokens, i >= n);
      any = i >= n;
      tokens.clear();
    }
  }
  if (!any) block(bits, tokens, true);
  bits.flush();
  const std::uint64_t a = (s2 % kAdler) << 16 | (s1 % kAdler);
  for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((a >> s) & 255);
  return out;
}

}  // namespace formsim::figure::detail
