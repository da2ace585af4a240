#include "formsim/core/parse.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace formsim {

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  // Decimal only: strtod also reads hex ("0x10", "0x1p3"), "inf", "nan"
  // and leading blanks, none of which a config value should be.
  bool digit = false;
  for (const char c : s) {
    if (c >= '0' && c <= '9')
      digit = true;
    else if (c != '+' && c != '-' && c != '.' && c != 'e' && c != 'E')
      return false;
  }
  if (!digit) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    return false;
  out = v;
  return true;
}

}  // namespace formsim
