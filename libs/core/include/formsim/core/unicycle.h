// formsim core: exact integration of the unicycle (thesis eq. 1-9 / 2-3).
#pragma once

#include <cmath>

#include "formsim/core/pose.h"

namespace formsim {

/// Pose after holding twist `u` for `dt_s` seconds from `X_W`, integrated
/// exactly along the arc (not Euler): for w != 0 the robot moves on a circle
/// of radius v/w. Series forms are used for small |w dt| (no 0/0, no
/// cancellation, fewer trig calls).
/// The same with cos/sin of the start heading given (c0, s0), for callers
/// that already have them.
inline Pose2 integrateUnicycle(const Pose2& X_W, double c0, double s0,
                               const Twist2& u, double dt_s) {
  const double dth = u.w * dt_s;
  double dx_R, dy_R;  // displacement in the robot frame at the start
  const double a = std::abs(dth);
  if (a < 1e-6) {
    const double ds = u.v * dt_s;
    dx_R = ds * (1.0 - dth * dth / 6.0);
    dy_R = ds * dth * 0.5;
  } else if (a < 0.05) {
    // Control-period turns are small (|w dt| <= 2.84 * 0.01): Taylor series
    // of sin(dth)/dth and (1 - cos(dth))/dth, whose first dropped terms
    // (dth^10 / 11!, dth^10 / 12!) are below 1e-20 here: as exact as the
    // library sin/cos, and much cheaper.
    const double t2 = dth * dth, ds = u.v * dt_s;
    const double sinc =
        1.0 -
        t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)));
    const double cosc =
        0.5 * dth *
        (1.0 -
         t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))));
    dx_R = ds * sinc;
    dy_R = ds * cosc;
  } else {
    const double r = u.v / u.w;
    dx_R = r * std::sin(dth);
    const double h = std::sin(0.5 * dth);
    dy_R = r * 2.0 * h * h;  // 1 - cos(dth), without the cancellation
  }
  return {X_W.x + c0 * dx_R - s0 * dy_R, X_W.y + s0 * dx_R + c0 * dy_R,
          wrapToPi(X_W.theta + dth)};
}

inline Pose2 integrateUnicycle(const Pose2& X_W, const Twist2& u, double dt_s) {
  return integrateUnicycle(X_W, std::cos(X_W.theta), std::sin(X_W.theta), u,
                           dt_s);
}

}  // namespace formsim
