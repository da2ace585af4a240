#include "formsim/formation/slot.h"

#include <cmath>

namespace formsim::formation {

Point2 Slot::p_L() const {
  return {separation_m * std::cos(bearing_rad),
          separation_m * std::sin(bearing_rad)};
}

Point2 desiredPoint_W(const Pose2& X_WL, const Slot& slot) {
  const Point2 p = rotate(slot.p_L(), X_WL.theta);
  return {X_WL.x + p.x, X_WL.y + p.y};
}

Point2 offsetPoint_W(const Pose2& X_WF, double offset_m) {
  return {X_WF.x + offset_m * std::cos(X_WF.theta),
          X_WF.y + offset_m * std::sin(X_WF.theta)};
}

void TrackingError::setAlpha(double alpha_rad) {
  alpha = wrapToPi(alpha_rad);
  cos_alpha = std::cos(alpha_rad);
  sin_alpha = std::sin(alpha_rad);
}

TrackingError trackingError(const Pose2& X_WL, const Twist2& u_L,
                            const Pose2& X_WF, const Slot& slot) {
  return trackingError(X_WL, std::cos(X_WL.theta), std::sin(X_WL.theta), u_L,
                       X_WF, std::cos(X_WF.theta), std::sin(X_WF.theta),
                       slot.p_L(), slot.offset_m);
}

Point2 errorRate(const TrackingError& e, const Twist2& u_F) {
  const double ca = e.cos_alpha, sa = e.sin_alpha;
  return {e.a * ca - e.b * sa - u_F.v + u_F.w * e.y_e,
          e.a * sa + e.b * ca - u_F.w * (e.d + e.x_e)};
}

SlotMeasure measureSlot(const Pose2& X_WL, const Pose2& X_WF, double offset_m) {
  const Point2 o = offsetPoint_W(X_WF, offset_m);
  const Pose2 rel = relative(X_WL, Pose2{o.x, o.y, 0.0});
  return {std::hypot(rel.x, rel.y), std::atan2(rel.y, rel.x)};
}

}  // namespace formsim::formation
