// formsim io (private): an 8-bit image as PNG bytes in memory, so that the
// file is written (and its write errors reported) by formsim::OutputFile
// rather than inside MRPT's or OpenCV's file writer, which report neither
// the reason nor a failed close.
#pragma once

#include <mrpt/img/CImage.h>

#include <string>

namespace formsim::io::detail {

/// PNG bytes of `img` (grey, or colour as RGB), written by libpng.
std::string encodePng(const mrpt::img::CImage& img);

/// Makes a cairo PDF's bytes depend on its content only: its
/// "/CreationDate (D:YYYYMMDDhhmmss" (the time it was made) is set to
/// 20000101000000, the same length, so the file stays valid. Does nothing
/// to a file without one; throws OutputError if it cannot be rewritten.
void fixPdfDate(const std::string& path);

}  // namespace formsim::io::detail
