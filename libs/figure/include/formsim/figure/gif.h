// formsim figure: an animated GIF of full frames (every frame the whole
// picture, from (0, 0): any frame can be taken out on its own), looping.
// The frames are mapped to one fixed palette here; giflib writes the file.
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
  /// One frame from its RGB pixels: each pixel's palette index (the
  /// nearest colour), row by row, w x h bytes. Frames can be mapped at
  /// once on several threads.
  std::string encode(const std::vector<std::uint8_t>& rgb) const;
  /// The same from a raster page of the writer's size (no RGB copy).
  std::string encode(const Canvas& page) const;
  /// The file, written by giflib: screen, palette, loop forever, the
  /// frames in order (each of w x h indices, from encode()).
  std::string file(const std::vector<std::string>& frames) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::figure
