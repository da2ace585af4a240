// formsim core: text to numbers, strictly.
#pragma once

#include <string>

namespace formsim {

/// True, with `out` set, if the whole of `s` (no surrounding blanks) is one
/// finite decimal number as strtod reads it (digits, sign, '.', exponent:
/// no hex such as 0x10 or 0x1p3, no inf/nan, no underflow or overflow);
/// `out` is untouched otherwise.
bool parseNumber(const std::string& s, double& out);

}  // namespace formsim
