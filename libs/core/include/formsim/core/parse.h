// formsim core: text to numbers, strictly.
#pragma once

#include <string>

namespace formsim {

/// True, with `out` set, if the whole of `s` (no surrounding blanks) is one
/// finite number as strtod reads it; `out` is untouched otherwise.
bool parseNumber(const std::string& s, double& out);

}  // namespace formsim
