// formsim formation: separation-separation (l-l) control of a follower
// that keeps its distances to two robots.
//
// J. P. Desai, J. Ostrowski and V. Kumar, "Controlling formations of
// multiple mobile robots", Proc. IEEE ICRA 1998, pp. 2864-2869 (the l-l
// controller). Written here on the follower's control point
// p = p_F + d (cos thF, sin thF), which is a single integrator:
//   pdot = M(thF) (v, w),  M = [cos thF, -d sin thF; sin thF, d cos thF],
// det M = d > 0. With rho_i = |p - p_i| the distances to the two robots'
// axle centres p_i, n_i = (p - p_i) / rho_i and pdot_i = v_i (cos th_i,
// sin th_i), rho_i dot = n_i . (pdot - pdot_i). Asking for
//   rho_i dot = alpha (l_i - rho_i)          (i = 1, 2)
// is the linear system N u = beta with rows n_i^T and
// beta_i = alpha (l_i - rho_i) + n_i . pdot_i; its solution u is the
// control point's velocity and (v, w) = M^-1 u. Then
//   V = ((l_1 - rho_1)^2 + (l_2 - rho_2)^2) / 2,  Vdot = -2 alpha V.
// N is singular when the follower is on the line through both robots
// (det N = n_1 x n_2 = sin of the angle between the two directions):
// |det N| is clamped to min_det, keeping its sign, as Desai's law divides
// by sin(gamma_1 - gamma_2). The follower converges to the intersection of
// the two circles on the side it starts on.
#pragma once

#include "formsim/core/params.h"
#include "formsim/formation/control.h"

namespace formsim::formation {

struct SeparationSeparationParams {
  double alpha = 1.0;     ///< decay rate of both distance errors [1/s], > 0
  double min_det = 0.05;  ///< clamp of |det N| near collinearity [-], > 0
  void visit(params::Visitor& v);
};

/// The law for a control point at p (follower heading cos/sin cf, sf,
/// offset d) keeping distances l1, l2 to robots 1 and 2 (poses and twists
/// as estimated).
Twist2 separationSeparationLaw(const Point2& p, double cf, double sf, double d,
                               const LeaderEstimate& r1, double l1,
                               const LeaderEstimate& r2, double l2,
                               const SeparationSeparationParams& prm);

/// The point at distance l1 from q1 and l2 from q2 on the side of the line
/// q1 -> q2 where `side` lies (left if on the line). Where the circles do
/// not meet, the point of the line through q1 and q2 whose two distance
/// errors are equal and opposite.
Point2 separationSeparationPoint(const Point2& q1, double l1, const Point2& q2,
                                 double l2, const Point2& side);

class SeparationSeparationController final : public Controller {
 public:
  explicit SeparationSeparationController(const SeparationSeparationParams& p)
      : p_(p) {}
  Twist2 command(const ControlInput& in) override;
  const char* name() const override { return "separation_separation"; }

 private:
  SeparationSeparationParams p_;
};

}  // namespace formsim::formation
