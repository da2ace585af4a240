// formsim figure (internal): a fast zlib stream (RFC 1950/1951) for
// filtered PNG scanlines: repeats of the byte 1 back (runs, the Up
// filter's zeros) and of the pixel 3 back become matches, the rest
// literals, each block Huffman-coded for its own symbols. 3 to 4 times
// faster than zlib's level 1 on a figure, whose redundancy is almost all
// runs; zlib's inflate reads it.
#pragma once

#include <string>

namespace formsim::figure::detail {

/// `raw` as a zlib stream; `bpp`: bytes per pixel (matches 1 and bpp back).
std::string rleZlib(const std::string& raw, unsigned bpp);

}  // namespace formsim::figure::detail
