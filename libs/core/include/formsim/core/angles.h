// formsim core: angle helpers. All angles in radians.
#pragma once

#include <cmath>

namespace formsim {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

/// Wraps an angle to (-pi, pi].
inline double wrapToPi(double a_rad) {
  if (a_rad > -kPi && a_rad <= kPi) return a_rad;  // fast path, the usual case
  a_rad = std::fmod(a_rad + kPi, kTwoPi);
  if (a_rad <= 0.0) a_rad += kTwoPi;
  return a_rad - kPi;
}

inline constexpr double deg2rad(double deg) { return deg * kPi / 180.0; }
inline constexpr double rad2deg(double rad) { return rad * 180.0 / kPi; }

}  // namespace formsim
