// formsim core: one description of a component's parameters, many uses.
//
// Each tunable component has a `Params` struct with its defaults in the
// member initialisers and a `void visit(params::Visitor&)` that names every
// field with its unit, doc and valid range, once. Loading from an .ini,
// writing config/reference.ini and validating all walk that one description,
// so the reference config cannot drift from the code. This header has no
// dependency (libs/formation uses it and must stay light); the .ini
// implementations of Visitor live in libs/config.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace formsim::params {

/// Valid interval for a number; bounds may be open or closed.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, any().hi, true, false}; }
  static Range nonNegative() { return {0.0, any().hi, false, false}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range open(double a, double b) { return {a, b, true, true}; }
  static Range atLeast(double a) { return {a, any().hi, false, false}; }

  bool contains(double v) const;
  /// Human text, e.g. "a number > 0" or "a number in (0, 1)".
  std::string describe(const char* what = "a number") const;
};

/// Visits every field of a Params struct. `unit` is an SI unit string
/// ("m", "rad/s", "1/s", "-" for dimensionless); `doc` is one short sentence.
class Visitor {
 public:
  virtual ~Visitor() = default;
  virtual void real(const char* key, double& value, const char* unit,
                    const char* doc, Range range = Range::any()) = 0;
  virtual void integer(const char* key, std::int64_t& value, const char* unit,
                       const char* doc, Range range = Range::any()) = 0;
  virtual void flag(const char* key, bool& value, const char* doc) = 0;
  virtual void text(const char* key, std::string& value, const char* doc) = 0;
  /// A string that must be one of `options`.
  virtual void choice(const char* key, std::string& value,
                      const std::vector<std::string>& options,
                      const char* doc) = 0;
  /// Whitespace- or comma-separated list of numbers.
  virtual void realList(const char* key, std::vector<double>& value,
                        const char* unit, const char* doc) = 0;
  /// Whitespace- or comma-separated list of names.
  virtual void textList(const char* key, std::vector<std::string>& value,
                        const char* doc) = 0;
};

}  // namespace formsim::params
