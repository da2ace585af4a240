// formsim core: the error types apps map to exit codes.
//
// Every problem caused by what a user gave us (config file, --set override,
// world file, command line) is reported by throwing InputError, whose message
// names the file, section, key, the value seen and what was expected. Only
// main() catches it; apps map it to exit code 2.
//
// An output that cannot be written (full disk, read-only file system, no
// permission) is an OutputError naming the file and the system's reason;
// apps map it to exit code 1 with that one line.
#pragma once

#include <stdexcept>
#include <string>

namespace formsim {

class InputError : public std::runtime_error {
 public:
  /// `where` is the source (a file path, or "--set"), `section`/`key` may be
  /// empty when not applicable.
  InputError(std::string where, std::string section, std::string key,
             std::string value, std::string expected);

  /// A free-form input error (e.g. a command-line problem).
  explicit InputError(const std::string& message);

  const std::string& where() const { return where_; }
  const std::string& section() const { return section_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& expected() const { return expected_; }

 private:
  std::string where_, section_, key_, value_, expected_;
};

/// An output file could not be written (or an old one removed): what() is
/// "cannot <verb> <path>: <reason>", e.g. "cannot write out/metrics.csv: No
/// space left on device".
class OutputError : public std::runtime_error {
 public:
  OutputError(std::string path, std::string reason,
              const std::string& verb = "write");
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_, reason_;
};

/// Always-on invariant check (not an assert: stays in release builds).
/// Violations are programming errors, reported as std::logic_error.
#define FORMSIM_CHECK(cond, msg)                                      \
  do {                                                                \
    if (!(cond))                                                      \
      ::formsim::detail::checkFailed(#cond, msg, __FILE__, __LINE__); \
  } while (0)

namespace detail {
[[noreturn]] void checkFailed(const char* cond, const std::string& msg,
                              const char* file, int line);
}  // namespace detail

}  // namespace formsim
