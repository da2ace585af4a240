#include "formsim/core/parse.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace formsim {

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    return false;
  out = v;
  return true;
}

}  // namespace formsim
