#include "truetype.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace formsim::figure::detail {

namespace {

void put16(std::string& s, unsigned v) {
  s += static_cast<char>((v >> 8) & 255);
  s += static_cast<char>(v & 255);
}

void put32(std::string& s, std::uint32_t v) {
  put16(s, v >> 16);
  put16(s, v & 0xffff);
}

void set16(std::string& s, std::size_t at, unsigned v) {
  s[at] = static_cast<char>((v >> 8) & 255);
  s[at + 1] = static_cast<char>(v & 255);
}

void set32(std::string& s, std::size_t at, std::uint32_t v) {
  set16(s, at, v >> 16);
  set16(s, at + 2, v & 0xffff);
}

/// The sum of a block's big-endian 32-bit words (zero-padded).
std::uint32_t checksum(const std::string& s, std::size_t at, std::size_t n) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < n; i += 4) {
    std::uint32_t w = 0;
    for (std::size_t k = 0; k < 4; ++k)
      w = w << 8 | (i + k < n ? static_cast<unsigned char>(s[at + i + k]) : 0u);
    sum += w;
  }
  return sum;
}

}  // namespace

TrueTypeFont::TrueTypeFont(const std::string& path) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  file_.assign(std::istreambuf_iterator<char>(in), {});
  const auto bad = [&](const std::string& why) {
    return std::runtime_error("font " + path + ": " + why);
  };
  if (!in.good() && !in.eof()) throw bad("cannot be read");
  const auto u8 = [&](std::size_t i) -> unsigned {
    if (i >= file_.size()) throw bad("cut short");
    return static_cast<unsigned char>(file_[i]);
  };
  const auto u16 = [&](std::size_t i) { return u8(i) << 8 | u8(i + 1); };
  const auto s16 = [&](std::size_t i) {
    return static_cast<int>(static_cast<std::int16_t>(u16(i)));
  };
  const auto u32 = [&](std::size_t i) {
    return std::uint32_t(u16(i)) << 16 | u16(i + 2);
  };
  const std::uint32_t version = u32(0);
  if (version != 0x00010000u && version != 0x74727565u)  // 1.0 or 'true'
    throw bad("not a TrueType font (no glyf outlines)");
  const unsigned n = u16(4);
  struct Want {
    const char* tag;
    Table* t;
  };
  const Want want[] = {{"head", &head_}, {"hhea", &hhea_}, {"maxp", &maxp_},
                       {"hmtx", &hmtx_}, {"loca", &loca_}, {"glyf", &glyf_},
                       {"cmap", &cmap_}, {"OS/2", &os2_},  {"name", &name_},
                       {"post", &post_}, {"cvt ", &cvt_},  {"fpgm", &fpgm_},
                       {"prep", &prep_}};
  for (unsigned i = 0; i < n; ++i) {
    const std::size_t r = 12 + 16 * std::size_t(i);
    u32(r + 12);  // the record is there
    for (const Want& w : want)
      if (file_.compare(r, 4, w.tag) == 0) {
        w.t->offset = u32(r + 8);
        w.t->length = u32(r + 12);
        if (std::uint64_t(w.t->offset) + w.t->length > file_.size())
          throw bad(std::string("table ") + w.tag + " outside the file");
        w.t->present = true;
      }
  }
  for (const char* tag :
       {"head", "hhea", "maxp", "hmtx", "loca", "glyf", "cmap"})
    if (!table(tag).present) throw bad(std::string("no ") + tag + " table");
  units_per_em_ = static_cast<int>(u16(head_.offset + 18));
  if (units_per_em_ < 16) throw bad("bad unitsPerEm");
  for (int k = 0; k < 4; ++k) bbox_[k] = s16(head_.offset + 36 + 2 * k);
  loca_long_ = s16(head_.offset + 50);
  num_glyphs_ = u16(maxp_.offset + 4);
  ascent_ = s16(hhea_.offset + 4);
  descent_ = s16(hhea_.offset + 6);
  num_hmetrics_ = u16(hhea_.offset + 34);
  if (num_hmetrics_ == 0 || num_hmetrics_ > num_glyphs_ ||
      hmtx_.length < 4 * num_hmetrics_ ||
      loca_.length < (num_glyphs_ + 1) * (loca_long_ ? 4u : 2u))
    throw bad("inconsistent glyph tables");
  cap_height_ = static_cast<int>(0.73 * units_per_em_);
  if (os2_.present && os2_.length >= 90 && u16(os2_.offset) >= 2)
    cap_height_ = s16(os2_.offset + 88);
  // The character map: Windows Unicode, full (format 12) or BMP (4).
  const std::size_t cm = cmap_.offset;
  const unsigned subtables = u16(cm + 2);
  int best = 0;
  for (unsigned i = 0; i < subtables; ++i) {
    const std::size_t r = cm + 4 + 8 * std::size_t(i);
    const unsigned platform = u16(r), encoding = u16(r + 2);
    const std::uint32_t off = u32(r + 4);
    const unsigned format = u16(cm + off);
    const int score = format == 12 && (platform == 3 || platform == 0) ? 3
                      : format == 4 && platform == 3 && encoding == 1  ? 2
                      : format == 4 && platform == 0                   ? 1
                                                                       : 0;
    if (score > best) {
      best = score;
      cmap_sub_ = static_cast<std::uint32_t>(cm + off);
      cmap_format_ = static_cast<int>(format);
    }
  }
  if (!best) throw bad("no Unicode character map");
  // The PostScript name, from a Windows (UTF-16) or Mac (Roman) record.
  if (name_.present) {
    const std::size_t nm = name_.offset;
    const unsigned count = u16(nm + 2), strings = u16(nm + 4);
    for (unsigned i = 0; i < count; ++i) {
      const std::size_t r = nm + 6 + 12 * std::size_t(i);
      if (u16(r + 6) != 6) continue;
      const unsigned platform = u16(r), len = u16(r + 8), off = u16(r + 10);
      std::string s;
      for (unsigned k = 0; k < len; k += platform == 3 ? 2 : 1) {
        const unsigned c = platform == 3 ? u16(nm + strings + off + k)
                                         : u8(nm + strings + off + k);
        if (c > 32 && c < 127 && c != '/' && c != '(' && c != ')' && c != '[' &&
            c != ']' && c != '<' && c != '>' && c != '{' && c != '}' &&
            c != '%')
          s += static_cast<char>(c);
      }
      if (!s.empty()) {
        ps_name_ = s;
        break;
      }
    }
  }
  glyph('A');  // the map can be read
  glyphOffset(static_cast<std::uint16_t>(num_glyphs_ - 1));
}

const TrueTypeFont::Table& TrueTypeFont::table(const char* tag) const {
  static const Table none;
  const std::string t(tag);
  if (t == "head") return head_;
  if (t == "hhea") return hhea_;
  if (t == "maxp") return maxp_;
  if (t == "hmtx") return hmtx_;
  if (t == "loca") return loca_;
  if (t == "glyf") return glyf_;
  if (t == "cmap") return cmap_;
  return none;
}

std::uint16_t TrueTypeFont::glyph(std::uint32_t c) const {
  const auto u8 = [&](std::size_t i) -> unsigned {
    return i < file_.size() ? static_cast<unsigned char>(file_[i]) : 0u;
  };
  const auto u16 = [&](std::size_t i) { return u8(i) << 8 | u8(i + 1); };
  const auto u32 = [&](std::size_t i) {
    return std::uint32_t(u16(i)) << 16 | u16(i + 2);
  };
  std::uint32_t g = 0;
  const std::size_t t = cmap_sub_;
  if (cmap_format_ == 12) {
    const std::uint32_t groups = u32(t + 12);
    std::uint32_t lo = 0, hi = groups;
    while (lo < hi) {
      const std::uint32_t mid = (lo + hi) / 2;
      const std::size_t r = t + 16 + 12 * std::size_t(mid);
      if (c < u32(r))
        hi = mid;
      else if (c > u32(r + 4))
        lo = mid + 1;
      else {
        g = u32(r + 8) + (c - u32(r));
        break;
      }
    }
  } else if (c <= 0xffff) {
    const unsigned segs = u16(t + 6) / 2;
    const std::size_t ends = t + 14, starts = ends + 2 * segs + 2,
                      deltas = starts + 2 * segs, ranges = deltas + 2 * segs;
    for (unsigned i = 0; i < segs; ++i) {
      if (u16(ends + 2 * i) < c) continue;
      const unsigned start = u16(starts + 2 * i);
      if (start > c) break;
      const unsigned delta = u16(deltas + 2 * i);
      const unsigned range = u16(ranges + 2 * i);
      if (range == 0) {
        g = (c + delta) & 0xffff;
      } else {
        const unsigned v = u16(ranges + 2 * i + range + 2 * (c - start));
        g = v ? (v + delta) & 0xffff : 0;
      }
      break;
    }
  }
  return g < num_glyphs_ ? static_cast<std::uint16_t>(g) : 0;
}

int TrueTypeFont::advance(std::uint16_t gid) const {
  const std::size_t k = std::min<std::size_t>(gid, num_hmetrics_ - 1);
  const std::size_t at = hmtx_.offset + 4 * k;
  return static_cast<unsigned char>(file_[at]) << 8 |
         static_cast<unsigned char>(file_[at + 1]);
}

std::uint32_t TrueTypeFont::glyphOffset(std::uint16_t gid) const {
  const std::size_t at = loca_.offset + (loca_long_ ? 4u : 2u) * gid;
  const auto b = [&](std::size_t i) {
    return std::uint32_t(static_cast<unsigned char>(file_[at + i]));
  };
  const std::uint32_t v = loca_long_
                              ? b(0) << 24 | b(1) << 16 | b(2) << 8 | b(3)
                              : (b(0) << 8 | b(1)) * 2u;
  if (v > glyf_.length)
    throw std::runtime_error("font " + path_ + ": glyph outside glyf");
  return v;
}

std::string TrueTypeFont::subset(const std::set<std::uint16_t>& wanted) const {
  // The glyphs kept: those asked, .notdef, and every composite's parts.
  std::set<std::uint16_t> keep(wanted.begin(), wanted.end());
  keep.insert(0);
  std::vector<std::uint16_t> todo(keep.begin(), keep.end());
  const auto u16 = [&](std::size_t i) -> unsigned {
    if (i + 1 >= file_.size())
      throw std::runtime_error("font " + path_ + ": cut short");
    return static_cast<unsigned char>(file_[i]) << 8 |
           static_cast<unsigned char>(file_[i + 1]);
  };
  while (!todo.empty()) {
    const std::uint16_t g = todo.back();
    todo.pop_back();
    if (g >= num_glyphs_) continue;
    const std::uint32_t a = glyphOffset(g), e = glyphOffset(g + 1);
    if (e <= a + 10) continue;  // empty
    std::size_t p = glyf_.offset + a;
    if (static_cast<std::int16_t>(u16(p)) >= 0) continue;  // simple
    p += 10;
    for (;;) {
      if (p + 4 > glyf_.offset + e) break;
      const unsigned flags = u16(p), part = u16(p + 2);
      if (part < num_glyphs_ && keep.insert(std::uint16_t(part)).second)
        todo.push_back(std::uint16_t(part));
      p += 4 + ((flags & 0x1) ? 4 : 2);
      if (flags & 0x8)
        p += 2;
      else if (flags & 0x40)
        p += 4;
      else if (flags & 0x80)
        p += 8;
      if (!(flags & 0x20)) break;
    }
  }
  const std::size_t count = std::size_t(*keep.rbegin()) + 1;
  // glyf and a long loca for glyphs 0 .. count - 1.
  std::string glyf, loca;
  for (std::size_t g = 0; g < count; ++g) {
    put32(loca, static_cast<std::uint32_t>(glyf.size()));
    if (!keep.count(static_cast<std::uint16_t>(g))) continue;
    const std::uint32_t a = glyphOffset(static_cast<std::uint16_t>(g)),
                        e = glyphOffset(static_cast<std::uint16_t>(g + 1));
    if (e > a) glyf.append(file_, glyf_.offset + a, e - a);
    while (glyf.size() % 4) glyf += '\0';
  }
  put32(loca, static_cast<std::uint32_t>(glyf.size()));
  // hmtx: a full metric per kept glyph position.
  std::string hmtx;
  for (std::size_t g = 0; g < count; ++g) {
    const std::size_t k = std::min(g, num_hmetrics_ - 1);
    put16(hmtx, static_cast<unsigned>(advance(static_cast<std::uint16_t>(g))));
    const std::size_t lsb_at =
        g < num_hmetrics_
            ? hmtx_.offset + 4 * k + 2
            : hmtx_.offset + 4 * num_hmetrics_ + 2 * (g - num_hmetrics_);
    put16(hmtx, lsb_at + 1 < hmtx_.offset + hmtx_.length ? u16(lsb_at) : 0u);
  }
  std::string head = file_.substr(head_.offset, head_.length);
  std::string hhea = file_.substr(hhea_.offset, hhea_.length);
  std::string maxp = file_.substr(maxp_.offset, maxp_.length);
  if (head.size() < 54 || hhea.size() < 36 || maxp.size() < 6)
    throw std::runtime_error("font " + path_ + ": short head, hhea or maxp");
  set32(head, 8, 0);   // checkSumAdjustment, set below
  set16(head, 50, 1);  // long loca
  set16(hhea, 34, static_cast<unsigned>(count));
  set16(maxp, 4, static_cast<unsigned>(count));
  struct Out {
    const char* tag;
    std::string data;
  };
  std::vector<Out> tables;  // in tag order, as the directory wants
  const auto copy = [&](const char* tag, const Table& t) {
    if (t.present) tables.push_back({tag, file_.substr(t.offset, t.length)});
  };
  // The tables a viewer may look for besides the outlines: OS/2, the
  // character map (it maps to empty glyphs too), post without names.
  copy("OS/2", os2_);
  copy("cmap", cmap_);
  copy("cvt ", cvt_);
  copy("fpgm", fpgm_);
  tables.push_back({"glyf", std::move(glyf)});
  tables.push_back({"head", std::move(head)});
  tables.push_back({"hhea", std::move(hhea)});
  tables.push_back({"hmtx", std::move(hmtx)});
  tables.push_back({"loca", std::move(loca)});
  tables.push_back({"maxp", std::move(maxp)});
  if (post_.present && post_.length >= 32) {
    std::string post = file_.substr(post_.offset, 32);
    set32(post, 0, 0x00030000u);  // version 3: no glyph names
    tables.push_back({"post", std::move(post)});
  }
  copy("prep", prep_);
  const auto n = static_cast<unsigned>(tables.size());
  unsigned pow2 = 1, log2 = 0;
  while (pow2 * 2 <= n) {
    pow2 *= 2;
    ++log2;
  }
  std::string out;
  put32(out, 0x00010000u);
  put16(out, n);
  put16(out, pow2 * 16);
  put16(out, log2);
  put16(out, n * 16 - pow2 * 16);
  std::size_t at = 12 + 16 * std::size_t(n), head_at = 0;
  for (const Out& t : tables) {
    out.append(t.tag, 4);
    put32(out, checksum(t.data, 0, t.data.size()));
    put32(out, static_cast<std::uint32_t>(at));
    put32(out, static_cast<std::uint32_t>(t.data.size()));
    if (std::string(t.tag) == "head") head_at = at;
    at += (t.data.size() + 3) / 4 * 4;
  }
  for (const Out& t : tables) {
    out += t.data;
    while (out.size() % 4) out += '\0';
  }
  set32(out, head_at + 8, 0xb1b0afbau - checksum(out, 0, out.size()));
  return out;
}

}  // namespace formsim::figure::detail
