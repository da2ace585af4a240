// formsim formation: slots and the leader-follower tracking error.
//
// Frames: W world, L leader, F follower. The follower is steered through its
// offset point o_F = p_F + d (cos thF, sin thF) (thesis eq. 2-10; d = 0.2 m in
// the thesis). A slot is a separation l [m] and a bearing psi [rad] measured
// counter-clockwise from the leader's heading: the desired point in L is
// (x_d, y_d) = l (cos psi, sin psi) (psi = pi straight behind, pi/2 on the
// leader's left). Note that thesis eq. 2-6 defines the bearing with an extra
// "+ pi - thL"; here the bearing is purely the angle in L, as the thesis's
// tables use it (psi = 7pi/6 puts the follower behind-right).
#pragma once

#include "formsim/core/params.h"
#include "formsim/core/pose.h"

namespace formsim::formation {

/// Where a follower should be relative to its leader.
struct Slot {
  double separation_m = 1.5;  ///< l >= 0 [m]
  double bearing_rad = kPi;   ///< psi [rad], CCW from the leader heading
  double offset_m = 0.2;      ///< d > 0 [m], the follower's control point

  /// (x_d, y_d) = l (cos psi, sin psi), the desired point in frame L [m].
  Point2 p_L() const;
};

/// Desired point c in W (thesis eq. 2-4): c = p_L + R(thL) (x_d, y_d).
Point2 desiredPoint_W(const Pose2& X_WL, const Slot& slot);

/// Offset point o_F in W (thesis eq. 2-10).
Point2 offsetPoint_W(const Pose2& X_WF, double offset_m);

/// Tracking error and the terms the control laws share.
struct TrackingError {
  double x_e = 0.0;    ///< e = R(thF)^T (c - o_F), x component [m] (eq. 2-13)
  double y_e = 0.0;    ///< y component [m]
  double alpha = 0.0;  ///< thL - thF, wrapped to (-pi, pi] [rad]
  double a = 0.0;      ///< feed-forward a = v_L - y_d w_L [m/s]
  double b = 0.0;      ///< feed-forward b = x_d w_L [m/s]
  double d = 0.2;      ///< offset d [m] the error was computed with
  double cos_alpha = 1.0;  ///< cos(alpha), kept so the laws need no trig
  double sin_alpha = 0.0;  ///< sin(alpha)

  double norm() const;  ///< |(x_e, y_e)| [m]
  /// Sets alpha and its cos/sin together (for hand-built errors).
  void setAlpha(double alpha_rad);
};

/// Tracking error of follower pose X_WF w.r.t. leader pose X_WL moving with
/// twist u_L, for `slot` (thesis eq. 2-13, with R(thF) as in the derivation;
/// the printed 2-13 uses thL by a slip).
TrackingError trackingError(const Pose2& X_WL, const Twist2& u_L,
                            const Pose2& X_WF, const Slot& slot);

/// The same, for callers that keep the slot's desired point p_L = (x_d, y_d)
/// (Slot::p_L(), constant) and the headings' cos/sin, e.g. a simulation
/// computing every robot's trig once per tick. Two fewer sin/cos pairs.
TrackingError trackingError(const Pose2& X_WL, double cos_thL, double sin_thL,
                            const Twist2& u_L, const Pose2& X_WF,
                            double cos_thF, double sin_thF, const Point2& p_L,
                            double offset_m);

/// Time derivative of (x_e, y_e) under follower command u_F, derived directly
/// (DESIGN.md; thesis eq. 2-14 with its sign slips on the b terms corrected):
///   xdot_e = a cos(alpha) - b sin(alpha) - v_F + w_F y_e
///   ydot_e = a sin(alpha) + b cos(alpha) - w_F (d + x_e)
Point2 errorRate(const TrackingError& e, const Twist2& u_F);

/// Actual separation and bearing of the follower's offset point as seen in
/// the leader frame: l = |p|, psi = atan2(p_y, p_x) in (-pi, pi].
struct SlotMeasure {
  double separation_m = 0.0;
  double bearing_rad = 0.0;
};
SlotMeasure measureSlot(const Pose2& X_WL, const Pose2& X_WF, double offset_m);

}  // namespace formsim::formation
