// formsim core: planar pose and twist value types.
//
// Naming follows the frames-in-names convention: `X_WR` is the pose of robot
// frame R expressed in world frame W. Units are SI: metres, radians, seconds.
// These are plain structs so that libs/formation stays free of MRPT; the
// conversions to mrpt::poses live in the libraries that use MRPT.
#pragma once

#include <cmath>

#include "formsim/core/angles.h"

namespace formsim {

/// Planar pose: position (x, y) [m] and heading theta [rad], counter-clockwise
/// from the x axis of the frame it is expressed in.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// Unicycle twist in the robot frame: forward speed v [m/s], yaw rate w
/// [rad/s].
struct Twist2 {
  double v = 0.0;
  double w = 0.0;
};

/// Point (x, y) [m].
struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

/// Rotates the vector (x, y) by angle a [rad] (counter-clockwise).
inline Point2 rotate(const Point2& p, double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}

/// Composition X_AC = X_AB (+) X_BC.
inline Pose2 compose(const Pose2& X_AB, const Pose2& X_BC) {
  const double c = std::cos(X_AB.theta), s = std::sin(X_AB.theta);
  return {X_AB.x + c * X_BC.x - s * X_BC.y, X_AB.y + s * X_BC.x + c * X_BC.y,
          wrapToPi(X_AB.theta + X_BC.theta)};
}

/// Relative pose X_BC = inverse(X_AB) (+) X_AC: "C seen from B".
inline Pose2 relative(const Pose2& X_AB, const Pose2& X_AC) {
  const double c = std::cos(X_AB.theta), s = std::sin(X_AB.theta);
  const double dx = X_AC.x - X_AB.x, dy = X_AC.y - X_AB.y;
  return {c * dx + s * dy, -s * dx + c * dy, wrapToPi(X_AC.theta - X_AB.theta)};
}

}  // namespace formsim
