#include "formsim/core/params.h"

#include <cmath>
#include <sstream>

namespace formsim::params {

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe(const char* what) const {
  std::ostringstream os;
  os.precision(10);
  os << what;
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    os << " in " << (lo_open ? "(" : "[") << lo << ", " << hi
       << (hi_open ? ")" : "]");
  } else if (has_lo) {
    os << (lo_open ? " > " : " >= ") << lo;
  } else if (has_hi) {
    os << (hi_open ? " < " : " <= ") << hi;
  }
  return os.str();
}

}  // namespace formsim::params
