// formsim core: output files written honestly.
//
// Every file formsim writes goes under a temporary name (<path>.part) and is
// renamed to its final name only once it is complete and on disk (flushed
// and fsync'ed): a crash, a signal or a full disk never leaves a truncated
// file under a final name. Every write is checked; a failure throws
// OutputError ("cannot write <path>: <the system's reason>").
//
// Files formsim reads from users and earlier runs are read with a bound:
// readBoundedFile (regular files only, never blocking on a FIFO).
#pragma once

#include <cstdint>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

namespace formsim {

/// One run per output directory: an exclusive lock on `dir` (flock(2) on
/// dir/.formsim.lock, which holds the owner's PID) for as long as the
/// object lives; the kernel releases it when the process ends, however it
/// ends, so a lock file left behind is never stale. Throws OutputError
/// ("cannot lock DIR: in use by process N ...") when another process holds
/// it. `dir` must exist.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::string& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  /// The lock file's name inside the directory.
  static constexpr const char* kFileName = ".formsim.lock";

 private:
  int fd_ = -1;
};

/// The temporary name of an output until it is complete: path + ".part".
std::string partPath(const std::string& path);

/// Throws OutputError naming `path` with errno `err`'s text.
[[noreturn]] void throwOutputError(const std::string& path, int err);

/// A file written as `path` + `suffix` (default ".part") through checked
/// write(2) calls (buffered), made durable and renamed to `path` by
/// commit(). Destroyed before commit() (an exception, a failed run), the
/// temporary is removed. Every failure throws OutputError naming `path`.
class OutputFile {
 public:
  explicit OutputFile(std::string path, const std::string& suffix = ".part");
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(const void* data, std::size_t n);
  void write(std::string_view s) { write(s.data(), s.size()); }
  /// How commit() makes the file durable.
  enum class Sync {
    now,   ///< fsync before the rename
    later  ///< no fsync: the file is staged, and made durable before it is
           ///< put in place (a FileSyncer, then commitSyncedFile(); or
           ///< commitFile())
  };
  /// Flushes, fsyncs (Sync::now), closes and renames the file to its final
  /// name.
  void commit(Sync sync = Sync::now);

  const std::string& path() const { return path_; }
  const std::string& tempPath() const { return tmp_; }

 private:
  void flushBuffer();
  std::string path_, tmp_;
  int fd_ = -1;
  std::string buf_;
};

/// Writes `text` to `path` through an OutputFile (temporary + rename).
/// A file the user named on the command line (`option`, e.g.
/// "--write-reference"): never through a symbolic link (InputError naming
/// the option: it would overwrite whatever the link points at), otherwise
/// written as writeFileAtomic() does.
void writeNamedFile(const std::string& option, const std::string& path,
                    std::string_view text);

void writeFileAtomic(const std::string& path, std::string_view text,
                     const std::string& suffix = ".part",
                     OutputFile::Sync sync = OutputFile::Sync::now);

/// fsyncs files on a thread of its own, in the order they are added, so
/// that the threads writing them never wait on the disk. wait() returns
/// once every file added is synced, and throws OutputError naming the
/// first that could not be (by the name given with it).
class FileSyncer {
 public:
  FileSyncer();
  /// Stops after the file being synced; those not synced yet are left as
  /// they are (an owner that puts them in place calls wait() first).
  ~FileSyncer();
  FileSyncer(const FileSyncer&) = delete;
  FileSyncer& operator=(const FileSyncer&) = delete;
  /// Syncs `path`; a failure is reported as `shown_as`'s.
  void add(const std::string& path, const std::string& shown_as);
  void wait();

 private:
  void work();
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::pair<std::string, std::string>> queue_;
  bool busy_ = false, stop_ = false;
  std::string failed_, why_;
  std::thread thread_;
};

/// Puts a complete file `from` (one another program wrote) in place as
/// `to`: fsync, then rename. Throws OutputError naming `to`.
void commitFile(const std::string& from, const std::string& to);

/// Puts a complete file `from` that is already on disk (a FileSyncer's
/// wait() returned after it) in place as `to`: the rename alone. Throws
/// OutputError naming `to`.
void commitSyncedFile(const std::string& from, const std::string& to);

/// Removes `path` if it exists (a file, or a directory and its contents).
/// Throws OutputError ("cannot remove <path>: ...") if it exists and cannot
/// be removed.
void removeOutput(const std::string& path);

/// What readBoundedFile found: the file's bytes, or what went wrong (for
/// the caller's own message).
struct BoundedFile {
  enum class Problem {
    none,
    cannot_stat,  ///< stat() failed: `error`
    not_regular,  ///< a directory, FIFO, device or socket: `mode`
    too_large,    ///< `size` bytes (`grew`: found while reading)
    cannot_open,  ///< open() failed: `error`
    replaced,     ///< no longer a regular file once open: `mode`, or
                  ///< fstat() failed: `error`
    cannot_read   ///< read() failed: `error`
  };
  Problem problem = Problem::none;
  int error = 0;
  unsigned mode = 0;  ///< st_mode
  std::uintmax_t size = 0;
  bool grew = false;
  std::string text;  ///< the bytes (problem none)
};

/// Reads `path` (a symbolic link followed) if it is a regular file of at
/// most `max_bytes`: checked before it is opened, once open (it may have
/// been replaced), and while it is read (it may grow). Opened without
/// blocking, so a FIFO put in its place cannot hang the caller.
BoundedFile readBoundedFile(const std::string& path, std::uintmax_t max_bytes);

}  // namespace formsim
