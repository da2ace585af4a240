#include "formsim/formation/separation_separation.h"

#include <cmath>

namespace formsim::formation {

void SeparationSeparationParams::visit(params::Visitor& v) {
  v.real("alpha", alpha, "1/s", "decay rate of both distance errors",
         params::Range::positive());
  v.real("min_det", min_det, "-",
         "clamp of |det N| when the follower is in line with both robots",
         params::Range::open(0.0, 1.0));
}

Twist2 separationSeparationLaw(const Point2& p, double cf, double sf, double d,
                               const LeaderEstimate& r1, double l1,
                               const LeaderEstimate& r2, double l2,
                               const SeparationSeparationParams& prm) {
  double n1x = p.x - r1.pose.x, n1y = p.y - r1.pose.y;
  double n2x = p.x - r2.pose.x, n2y = p.y - r2.pose.y;
  const double rho1 = std::hypot(n1x, n1y), rho2 = std::hypot(n2x, n2y);
  if (!(rho1 > 1e-9) || !(rho2 > 1e-9)) return {0.0, 0.0};  // on a robot
  n1x /= rho1;
  n1y /= rho1;
  n2x /= rho2;
  n2y /= rho2;
  const double b1 = prm.alpha * (l1 - rho1) +
                    r1.twist.v * (n1x * r1.cos_th + n1y * r1.sin_th);
  const double b2 = prm.alpha * (l2 - rho2) +
                    r2.twist.v * (n2x * r2.cos_th + n2y * r2.sin_th);
  double det = n1x * n2y - n1y * n2x;
  if (std::abs(det) < prm.min_det) det = det < 0.0 ? -prm.min_det : prm.min_det;
  // u = N^-1 beta, N = [n1x n1y; n2x n2y]
  const double ux = (n2y * b1 - n1y * b2) / det;
  const double uy = (-n2x * b1 + n1x * b2) / det;
  // (v, w) = M^-1 u
  return {cf * ux + sf * uy, (-sf * ux + cf * uy) / d};
}

Point2 separationSeparationPoint(const Point2& q1, double l1, const Point2& q2,
                                 double l2, const Point2& side) {
  const double dx = q2.x - q1.x, dy = q2.y - q1.y;
  const double D = std::hypot(dx, dy);
  if (!(D > 1e-12)) return {q1.x + l1, q1.y};
  const double ex = dx / D, ey = dy / D;
  // Along q1 -> q2: a = (l1^2 - l2^2 + D^2) / (2 D); across: h.
  double a = (l1 * l1 - l2 * l2 + D * D) / (2.0 * D);
  double h2 = l1 * l1 - a * a;
  if (h2 < 0.0) {
    // The circles do not meet: the point of the line through q1 and q2
    // whose two distance errors are equal and opposite (least squares).
    if (l1 > D + l2)
      a = 0.5 * (l1 + D + l2);  // circle 1 holds circle 2: beyond q2
    else if (l2 > D + l1)
      a = 0.5 * (D - l1 - l2);  // circle 2 holds circle 1: behind q1
    else
      a = 0.5 * (D + l1 - l2);  // apart: between them
    h2 = 0.0;
  }
  const double h = std::sqrt(h2);
  const double cross = ex * (side.y - q1.y) - ey * (side.x - q1.x);
  const double s = cross < 0.0 ? -1.0 : 1.0;
  return {q1.x + a * ex - s * h * ey, q1.y + a * ey + s * h * ex};
}

Twist2 SeparationSeparationController::command(const ControlInput& in) {
  if (!in.second.valid) return {0.0, 0.0};
  const double d = in.slot.offset_m;
  const Point2 p{in.pose.x + d * in.cos_th, in.pose.y + d * in.sin_th};
  return separationSeparationLaw(p, in.cos_th, in.sin_th, d, in.leader,
                                 in.slot.separation_m, in.second,
                                 in.second_separation_m, p_);
}

}  // namespace formsim::formation
