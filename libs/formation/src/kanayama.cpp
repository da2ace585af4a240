#include "formsim/formation/kanayama.h"

#include <cmath>

namespace formsim::formation {

void KanayamaParams::visit(params::Visitor& v) {
  v.real("k_x", k_x, "1/s", "along-track gain", params::Range::positive());
  v.real("k_y", k_y, "1/m^2", "cross-track gain", params::Range::positive());
  v.real("k_theta", k_theta, "1/m", "heading gain", params::Range::positive());
}

KanayamaError kanayamaError(const ControlInput& in) {
  const LeaderEstimate& l = in.leader;
  const double d = in.slot.offset_m;
  // r = p_L + R(thL) (x_d - d, y_d)
  const double xr = in.p_L.x - d, yr = in.p_L.y;
  const double rx = l.pose.x + l.cos_th * xr - l.sin_th * yr;
  const double ry = l.pose.y + l.sin_th * xr + l.cos_th * yr;
  const double dx = rx - in.pose.x, dy = ry - in.pose.y;
  KanayamaError e;
  e.x_e = in.cos_th * dx + in.sin_th * dy;
  e.y_e = -in.sin_th * dx + in.cos_th * dy;
  e.theta_e = wrapToPi(l.pose.theta - in.pose.theta);
  e.v_r = l.twist.v - yr * l.twist.w;
  e.w_r = l.twist.w;
  e.b = xr * l.twist.w;
  return e;
}

Twist2 kanayamaLaw(const KanayamaError& e, const KanayamaParams& p) {
  // |v_r| on the heading term keeps Vdot <= 0 when the reference reverses
  // (v_r < 0); for v_r > 0 it is Kanayama's law as published.
  return {e.v_r * std::cos(e.theta_e) + p.k_x * e.x_e,
          e.w_r + e.v_r * p.k_y * e.y_e +
              std::abs(e.v_r) * p.k_theta * std::sin(e.theta_e)};
}

}  // namespace formsim::formation
