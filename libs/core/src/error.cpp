#include "formsim/core/error.h"

#include <cstdio>
#include <sstream>

namespace formsim {

namespace {
/// A value, key or section as shown in messages: non-printable bytes as
/// \xNN, cut after 80 characters with an ellipsis, so a binary file or a
/// megabyte-long key cannot garble or flood the terminal.
std::string printable(const std::string& v, std::size_t max = 80) {
  std::string out;
  for (unsigned char c : v) {
    if (out.size() >= max) {
      out += "\u2026";
      break;
    }
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

std::string formatInputError(const std::string& where,
                             const std::string& section, const std::string& key,
                             const std::string& value,
                             const std::string& expected) {
  std::ostringstream os;
  os << where;
  if (!section.empty() || !key.empty() || !value.empty()) os << ":";
  if (!section.empty()) os << " [" << printable(section) << "]";
  if (!key.empty())
    os << " " << printable(key) << " = '" << printable(value) << "'";
  else if (!value.empty())
    os << " '" << printable(value) << "'";
  os << ": expected " << expected;
  return os.str();
}
}  // namespace

InputError::InputError(std::string where, std::string section, std::string key,
                       std::string value, std::string expected)
    : std::runtime_error(
          formatInputError(where, section, key, value, expected)),
      where_(std::move(where)),
      section_(std::move(section)),
      key_(std::move(key)),
      value_(std::move(value)),
      expected_(std::move(expected)) {}

InputError::InputError(const std::string& message)
    : std::runtime_error(message) {}

OutputError::OutputError(std::string path, std::string reason,
                         const std::string& verb)
    : std::runtime_error("cannot " + verb + " " + printable(path, 4096) + ": " +
                         reason),
      path_(std::move(path)),
      reason_(std::move(reason)) {}

namespace detail {
void checkFailed(const char* cond, const std::string& msg, const char* file,
                 int line) {
  std::ostringstream os;
  os << "formsim internal check failed: " << cond << " (" << msg << ") at "
     << file << ":" << line;
  throw std::logic_error(os.str());
}
}  // namespace detail

}  // namespace formsim
