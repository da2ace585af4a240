// formsim figure (internal): a TrueType font file read for embedding in a
// PDF: its character map, advances and metrics, and subsets of it holding
// only the glyphs a page uses (glyph ids kept, so the PDF's CIDs are the
// font's glyph ids).
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace formsim::figure::detail {

class TrueTypeFont {
 public:
  /// Reads a TrueType (glyf outlines) file; throws std::runtime_error
  /// naming the file if it is not one (an OpenType CFF font, a collection,
  /// a short or damaged file).
  explicit TrueTypeFont(const std::string& path);

  /// The glyph of a Unicode code point (0, .notdef, if none).
  std::uint16_t glyph(std::uint32_t code_point) const;
  /// A glyph's advance in font units.
  int advance(std::uint16_t gid) const;
  int unitsPerEm() const { return units_per_em_; }
  int ascent() const { return ascent_; }    ///< font units, > 0
  int descent() const { return descent_; }  ///< font units, < 0
  int capHeight() const { return cap_height_; }
  /// xMin, yMin, xMax, yMax in font units.
  const int* bbox() const { return bbox_; }
  /// The PostScript name (name table id 6), or "Font".
  const std::string& postscriptName() const { return ps_name_; }
  std::size_t numGlyphs() const { return num_glyphs_; }

  /// A complete font file with the outlines of `glyphs` (and of the glyphs
  /// their composites use, and .notdef) only; the others are empty, and
  /// glyphs after the last one used are left out.
  std::string subset(const std::set<std::uint16_t>& glyphs) const;

 private:
  struct Table {
    std::uint32_t offset = 0, length = 0;
    bool present = false;
  };
  const Table& table(const char* tag) const;
  std::uint32_t glyphOffset(std::uint16_t gid) const;
  std::string file_;
  std::string path_;
  Table head_, hhea_, maxp_, hmtx_, loca_, glyf_, cmap_, os2_, name_, post_,
      cvt_, fpgm_, prep_;
  int units_per_em_ = 2048, ascent_ = 0, descent_ = 0, cap_height_ = 0;
  int bbox_[4] = {0, 0, 0, 0};
  int loca_long_ = 0;
  std::size_t num_glyphs_ = 0, num_hmetrics_ = 0;
  std::uint32_t cmap_sub_ = 0;  // offset of the chosen cmap subtable
  int cmap_format_ = 0;
  std::string ps_name_ = "Font";
};

}  // namespace formsim::figure::detail
