#include "formsim/core/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "formsim/core/error.h"

namespace fs = std::filesystem;

namespace formsim {

void writeNamedFile(const std::string& option, const std::string& path,
                    std::string_view text) {
  std::error_code ec;
  if (fs::is_symlink(path, ec))
    throw InputError(option, "", "", path,
                     "a path that is not a symbolic link (formsim does not "
                     "write through links)");
  writeFileAtomic(path, text);
}

DirectoryLock::DirectoryLock(const std::string& dir) {
  const std::string path = (fs::path(dir) / kFileName).string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) throw OutputError(path, std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw OutputError(dir, path + " is not a regular file", "lock");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw OutputError(dir, std::strerror(err), "lock");
    std::string pid(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' '))
      pid.pop_back();
    throw OutputError(dir,
                      "in use by process " + (pid.empty() ? "?" : pid) +
                          " (another formsim run on the same --out)",
                      "lock");
  }
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) !=
                                      static_cast<ssize_t>(me.size())) {
    const int err = errno;
    ::close(fd_);
    throw OutputError(path, std::strerror(err));
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

namespace {
constexpr std::size_t kBufferSize = 64 * 1024;

/// fsync's the file at `path`; returns 0 or the errno.
int syncFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  int e = 0;
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) e = errno;
  if (::close(fd) != 0 && e == 0) e = errno;
  return e;
}
}  // namespace

std::string partPath(const std::string& path) { return path + ".part"; }

void throwOutputError(const std::string& path, int err) {
  throw OutputError(path, std::strerror(err));
}

OutputFile::OutputFile(std::string path, const std::string& suffix)
    : path_(std::move(path)), tmp_(path_ + suffix) {
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throwOutputError(path_, errno);
  buf_.reserve(kBufferSize);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void OutputFile::write(const void* data, std::size_t n) {
  if (fd_ < 0) throw OutputError(path_, "written after it was closed");
  if (buf_.size() + n > kBufferSize) flushBuffer();
  if (n >= kBufferSize) {
    // Large blocks go straight through.
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        throwOutputError(path_, errno);
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
    return;
  }
  buf_.append(static_cast<const char*>(data), n);
}

void OutputFile::flushBuffer() {
  std::size_t done = 0;
  while (done < buf_.size()) {
    const ssize_t w = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      throwOutputError(path_, errno);
    }
    done += static_cast<std::size_t>(w);
  }
  buf_.clear();
}

void OutputFile::commit(Sync sync) {
  if (fd_ < 0) throw OutputError(path_, "committed twice");
  flushBuffer();
  if (sync == Sync::now && ::fsync(fd_) != 0 && errno != EINVAL)
    throwOutputError(path_, errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp_.c_str());
    throwOutputError(path_, e);
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp_.c_str());
    throwOutputError(path_, e);
  }
}

void writeFileAtomic(const std::string& path, std::string_view text,
                     const std::string& suffix, OutputFile::Sync sync) {
  OutputFile f(path, suffix);
  f.write(text);
  f.commit(sync);
}

FileSyncer::FileSyncer() : thread_([this] { work(); }) {}

FileSyncer::~FileSyncer() {
  {
    std::lock_guard<std::mutex> lock(m_);
    queue_.clear();
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void FileSyncer::add(const std::string& path, const std::string& shown_as) {
  {
    std::lock_guard<std::mutex> lock(m_);
    queue_.emplace_back(path, shown_as);
  }
  cv_.notify_all();
}

void FileSyncer::wait() {
  std::unique_lock<std::mutex> lock(m_);
  cv_.wait(lock, [this] { return queue_.empty() && !busy_; });
  if (!failed_.empty()) throw OutputError(failed_, why_);
}

void FileSyncer::work() {
  std::unique_lock<std::mutex> lock(m_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopped, nothing left
    const auto [path, shown_as] = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    const int e = syncFile(path);
    lock.lock();
    busy_ = false;
    if (e && failed_.empty()) {
      failed_ = shown_as;
      why_ = std::strerror(e);
    }
    cv_.notify_all();
  }
}

void commitSyncedFile(const std::string& from, const std::string& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) throwOutputError(to, errno);
}

void commitFile(const std::string& from, const std::string& to) {
  if (const int e = syncFile(from)) throwOutputError(to, e);
  commitSyncedFile(from, to);
}

void removeOutput(const std::string& path) {
  std::error_code ec;
  const auto st = fs::symlink_status(path, ec);
  if (ec || !fs::exists(st)) return;
  if (fs::is_directory(st))
    fs::remove_all(path, ec);
  else
    fs::remove(path, ec);
  if (ec) throw OutputError(path, ec.message(), "remove");
}

BoundedFile readBoundedFile(const std::string& path, std::uintmax_t max_bytes) {
  using P = BoundedFile::Problem;
  BoundedFile f;
  const auto fail = [&f](P p, int error = 0) {
    f.problem = p;
    f.error = error;
    return f;
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return fail(P::cannot_stat, errno);
  f.mode = st.st_mode;
  f.size = static_cast<std::uintmax_t>(st.st_size);
  if (!S_ISREG(st.st_mode)) return fail(P::not_regular);
  if (f.size > max_bytes) return fail(P::too_large);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fail(P::cannot_open, errno);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0) return fail(P::replaced, errno);
  f.mode = st.st_mode;
  f.size = static_cast<std::uintmax_t>(st.st_size);
  if (!S_ISREG(st.st_mode)) return fail(P::replaced);
  if (f.size > max_bytes) return fail(P::too_large);
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(P::cannot_read, errno);
    if (n == 0) return f;
    f.text.append(buf, static_cast<std::size_t>(n));
    if (f.text.size() > max_bytes) {
      f.size = f.text.size();
      f.grew = true;
      f.text.clear();
      return fail(P::too_large);
    }
  }
}

}  // namespace formsim
