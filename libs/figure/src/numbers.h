// formsim figure, internal: numbers as the PDF and SVG pages write them.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>

namespace formsim::figure::detail {

/// `v` with two decimals, the same characters as std::to_chars(fixed, 2)
/// ("-0.00" for a small negative), several times faster: v * 100 rounded
/// to an integer and its digits written out. Where that product lies near
/// a halfway point (where its own rounding could decide) and for huge
/// values, to_chars itself. `out` has room for 32 characters; returns the
/// end.
inline char* fixed2(char* out, double v) {
  const double r = std::fabs(v) * 100.0;
  const double whole = std::floor(r);
  if (!(r < 1e15) || std::fabs(r - whole - 0.5) < 1e-6)
    return std::to_chars(out, out + 32, v, std::chars_format::fixed, 2).ptr;
  std::uint64_t k =
      static_cast<std::uint64_t>(r - whole < 0.5 ? whole : whole + 1);
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + k % 10);
    k /= 10;
  } while (k || n < 3);  // at least "0.00"
  char* p = out;
  if (std::signbit(v)) *p++ = '-';
  while (n > 2) *p++ = digits[--n];
  *p++ = '.';
  *p++ = digits[1];
  *p++ = digits[0];
  return p;
}

}  // namespace formsim::figure::detail
