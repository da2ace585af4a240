#include "png_bytes.h"

#include <png.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "formsim/core/files.h"

namespace formsim::io::detail {

namespace {
void appendPng(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))
      ->append(reinterpret_cast<const char*>(data), n);
}
void flushPng(png_structp) {}
void warnPng(png_structp, png_const_charp) {}

/// libpng's calls for `img`; false if libpng failed (its error jumps back
/// here: nothing in this frame needs destroying).
bool writeImage(png_structp png, png_infop info, const mrpt::img::CImage& img,
                std::string* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  const auto w = static_cast<png_uint_32>(img.getWidth());
  const auto h = static_cast<png_uint_32>(img.getHeight());
  const bool colour = img.isColor();
  png_set_write_fn(png, out, appendPng, flushPng);
  png_set_IHDR(png, info, w, h, 8,
               colour ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (colour) png_set_bgr(png);  // MRPT keeps BGR
  for (png_uint_32 r = 0; r < h; ++r)
    png_write_row(png, const_cast<png_bytep>(img.ptrLine<std::uint8_t>(r)));
  png_write_end(png, info);
  return true;
}
}  // namespace

std::string encodePng(const mrpt::img::CImage& img) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, warnPng);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::string out;
  const bool ok = info && writeImage(png, info, img, &out);
  png_destroy_write_struct(&png, &info);
  if (!ok) throw std::runtime_error("PNG: libpng could not write the image");
  return out;
}

void fixPdfDate(const std::string& path) {
  std::string pdf;
  {
    std::ifstream f(path, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    pdf = ss.str();
  }
  static const std::string key = "/CreationDate (D:";
  const auto at = pdf.find(key);
  if (at == std::string::npos || at + key.size() + 14 > pdf.size()) return;
  const std::string fixed = "20000101000000";
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    char& c = pdf[at + key.size() + i];
    if (c < '0' || c > '9') return;
    c = fixed[i];
  }
  writeFileAtomic(path, pdf);
}

}  // namespace formsim::io::detail
