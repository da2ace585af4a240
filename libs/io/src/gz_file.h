// formsim io (private): an MRPT stream that writes a gzip file through
// formsim::OutputFile, so that every write error is reported with the
// system's reason (OutputError) and the file gets its final name only once
// complete (MRPT's CFileGZOutputStream ignores gzclose's result and names
// no reason).
#pragma once

#include <mrpt/io/CStream.h>
#include <zlib.h>

#include <string>

#include "formsim/core/files.h"

namespace formsim::io::detail {

class GzFile final : public mrpt::io::CStream {
 public:
  /// Opens `path`.part; `level` is zlib's (MRPT's default is 1).
  explicit GzFile(const std::string& path, int level = 1);
  ~GzFile() override;

  size_t Read(void*, size_t) override;
  size_t Write(const void* buf, size_t n) override;
  uint64_t Seek(int64_t, mrpt::io::CStream::TSeekOrigin) override;
  uint64_t getTotalBytesCount() const override { return total_; }
  uint64_t getPosition() const override { return total_; }

  /// Ends the gzip stream, makes the file durable and renames it into place.
  void commit();

 private:
  void deflateSome(int flush);
  OutputFile file_;
  z_stream z_{};
  bool open_ = false;
  uint64_t total_ = 0;
  unsigned char out_[64 * 1024];
};

}  // namespace formsim::io::detail
