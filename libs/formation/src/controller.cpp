#include "formsim/formation/controller.h"

#include <algorithm>
#include <cmath>

namespace formsim::formation {

void LyapunovParams::visit(params::Visitor& v) {
  v.real("k1", k1, "1/s", "gain on the along-track error x_e",
         params::Range::positive());
  v.real("k2", k2, "1/s", "gain on the cross-track error y_e",
         params::Range::positive());
}

void FeedbackLinearizationParams::visit(params::Visitor& v) {
  v.real("alpha0", alpha0, "1/s", "closed-loop decay rate: edot = -alpha0 e",
         params::Range::positive());
  v.real("min_denominator_m", min_denominator_m, "m",
         "clamp of |d + x_e| near the x_e = -d singularity",
         params::Range::positive());
}

void SaturationParams::visit(params::Visitor& v) {
  v.flag("enabled", enabled,
         "saturate follower commands to the limits below (keeps curvature)");
  v.real("max_v_mps", max_v_mps, "m/s", "linear speed limit",
         params::Range::positive());
  v.real("max_w_radps", max_w_radps, "rad/s", "angular speed limit",
         params::Range::positive());
  v.real("wheel_radius_m", wheel_radius_m, "m",
         "wheel radius used for the wheel-speed limit",
         params::Range::positive());
  v.real("wheel_separation_m", wheel_separation_m, "m",
         "distance between the wheel contact points",
         params::Range::positive());
  v.real("max_wheel_radps", max_wheel_radps, "rad/s", "wheel speed limit",
         params::Range::positive());
}

Twist2 lyapunovLaw(const TrackingError& e, const LyapunovParams& p) {
  const double ca = e.cos_alpha, sa = e.sin_alpha;
  return {e.a * ca - e.b * sa + p.k1 * e.x_e,
          (e.a * sa + e.b * ca + p.k2 * e.y_e) / e.d};
}

Twist2 feedbackLinearizationLaw(const TrackingError& e,
                                const FeedbackLinearizationParams& p) {
  const double ca = e.cos_alpha, sa = e.sin_alpha;
  double den = e.d + e.x_e;
  if (std::abs(den) < p.min_denominator_m)
    den = den < 0.0 ? -p.min_denominator_m : p.min_denominator_m;
  const double w = (e.a * sa + e.b * ca + p.alpha0 * e.y_e) / den;
  const double v = e.a * ca - e.b * sa + p.alpha0 * e.x_e + w * e.y_e;
  return {v, w};
}

Twist2 saturate(const Twist2& u, const SaturationParams& p) {
  if (!p.enabled) return u;
  double s = 1.0;
  const auto limit = [&s](double value, double max) {
    const double a = std::abs(value);
    if (a > max) s = std::min(s, max / a);
  };
  limit(u.v, p.max_v_mps);
  limit(u.w, p.max_w_radps);
  const double half_track = 0.5 * p.wheel_separation_m;
  limit((u.v + u.w * half_track) / p.wheel_radius_m, p.max_wheel_radps);
  limit((u.v - u.w * half_track) / p.wheel_radius_m, p.max_wheel_radps);
  return {s * u.v, s * u.w};
}

void updateTrackingError(ControlInput& in) {
  const LeaderEstimate& l = in.leader;
  in.error = trackingError(l.pose, l.cos_th, l.sin_th, l.twist, in.pose,
                           in.cos_th, in.sin_th, in.p_L, in.slot.offset_m);
}

}  // namespace formsim::formation
