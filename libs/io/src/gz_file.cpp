#include "gz_file.h"

#include <stdexcept>

#include "formsim/core/error.h"

namespace formsim::io::detail {

GzFile::GzFile(const std::string& path, int level) : file_(path) {
  // windowBits 15 + 16: a gzip header and trailer, as gzopen writes.
  if (deflateInit2(&z_, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) !=
      Z_OK)
    throw OutputError(path, "zlib could not be initialised");
  open_ = true;
}

GzFile::~GzFile() {
  if (open_) deflateEnd(&z_);
}

size_t GzFile::Read(void*, size_t) {
  throw std::logic_error("GzFile is write-only");
}

uint64_t GzFile::Seek(int64_t, mrpt::io::CStream::TSeekOrigin) {
  throw std::logic_error("GzFile cannot seek");
}

void GzFile::deflateSome(int flush) {
  for (;;) {
    z_.next_out = out_;
    z_.avail_out = sizeof out_;
    const int rc = deflate(&z_, flush);
    if (rc == Z_STREAM_ERROR)
      throw OutputError(file_.path(), "zlib stream error");
    file_.write(out_, sizeof out_ - z_.avail_out);
    if (z_.avail_out != 0 || rc == Z_STREAM_END) break;
  }
}

size_t GzFile::Write(const void* buf, size_t n) {
  if (!open_) throw OutputError(file_.path(), "written after it was closed");
  z_.next_in = static_cast<Bytef*>(const_cast<void*>(buf));
  z_.avail_in = static_cast<uInt>(n);
  while (z_.avail_in > 0) deflateSome(Z_NO_FLUSH);
  total_ += n;
  return n;
}

void GzFile::commit() {
  z_.next_in = nullptr;
  z_.avail_in = 0;
  deflateSome(Z_FINISH);
  deflateEnd(&z_);
  open_ = false;
  file_.commit();
}

}  // namespace formsim::io::detail
