// formsim figure: an animated GIF of full frames (every frame the whole
// picture, from (0, 0): any frame can be taken out on its own), looping.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formsim/figure/canvas.h"

namespace formsim::figure {

class GifWriter {
 public:
  /// Frames of w x h px shown `delay_cs` hundredths of a second each. The
  /// palette holds `colours` exactly (the figure's own, up to 32), blends
  /// of each with white (anti-aliased edges), and greys.
  GifWriter(int w, int h, int delay_cs, const std::vector<Rgb>& colours);
  ~GifWriter();
  /// One frame's bytes from its RGB pixels, row by row:
  /// each pixel the palette's nearest colour, LZW-coded. Frames can be
  /// encoded at once on several threads.
  std::string encode(const std::vector<std::uint8_t>& rgb) const;
  /// The same from a raster page of the writer's size (no RGB copy).
  std::string encode(const Canvas& page) const;
  /// The file: header, palette, loop forever, the frames in order.
  std::string file(const std::vector<std::string>& frames) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::figure
