// formsim core: exact integration of the unicycle (thesis eq. 1-9 / 2-3).
#pragma once

#include <cmath>

#include "formsim/core/pose.h"

namespace formsim {

/// Pose after holding twist `u` for `dt_s` seconds from `X_W`, integrated
/// exactly along the arc (not Euler): for w != 0 the robot moves on a circle
/// of radius v/w. A series form is used for |w dt| < 1e-6 to avoid 0/0.
inline Pose2 integrateUnicycle(const Pose2& X_W, const Twist2& u, double dt_s) {
  const double dth = u.w * dt_s;
  const double s0 = std::sin(X_W.theta), c0 = std::cos(X_W.theta);
  double dx_R, dy_R;  // displacement in the robot frame at the start
  if (std::abs(dth) < 1e-6) {
    const double ds = u.v * dt_s;
    dx_R = ds * (1.0 - dth * dth / 6.0);
    dy_R = ds * dth * 0.5;
  } else {
    const double r = u.v / u.w;
    dx_R = r * std::sin(dth);
    dy_R = r * (1.0 - std::cos(dth));
  }
  return {X_W.x + c0 * dx_R - s0 * dy_R, X_W.y + s0 * dx_R + c0 * dy_R,
          wrapToPi(X_W.theta + dth)};
}

}  // namespace formsim
