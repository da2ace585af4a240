#include "formsim/core/error.h"

#include <sstream>

namespace formsim {

namespace {
std::string formatInputError(const std::string& where,
                             const std::string& section, const std::string& key,
                             const std::string& value,
                             const std::string& expected) {
  std::ostringstream os;
  os << where << ":";
  if (!section.empty()) os << " [" << section << "]";
  if (!key.empty())
    os << " " << key << " = '" << value << "'";
  else if (!value.empty())
    os << " '" << value << "'";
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
