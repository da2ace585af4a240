#include "formsim/sensors/gyro.h"

#include <cmath>

namespace formsim::sensors {

void GyroParams::visit(params::Visitor& v) {
  const auto nn = params::Range::nonNegative();
  v.real("noise_density", noise_density, "rad/s/sqrt(Hz)",
         "white rate noise density: an angle random walk of this times "
         "sqrt(t) (MPU-9250 datasheet: 0.01 deg/s/sqrt(Hz))",
         params::Range::closed(0.0, 1.0));
  v.real("bias_instability_radps", bias_instability_radps, "rad/s",
         "std of the bias wandering from its calibrated value (assumed "
         "0.005 deg/s)",
         params::Range::closed(0.0, 1.0));
  v.real("bias_correlation_s", bias_correlation_s, "s",
         "correlation time of the bias wander", params::Range::positive());
  v.real("calibration_s", calibration_s, "s",
         "start-up calibration: the gyro averaged at rest this long; the bias "
         "left is noise_density / sqrt(calibration_s)",
         params::Range::positive());
  v.real("scale_std", scale_std, "-",
         "std of the scale-factor error, relative, drawn once per robot", nn);
}

Gyro::Gyro(const GyroParams& p, double yaw0_rad, bool exact, Rng rng)
    : p_(p), exact_(exact), rng_(rng), yaw_(yaw0_rad) {
  if (exact_) return;
  scale_ = rng_.normal(0.0, p_.scale_std);
  bias0_ = rng_.normal(0.0, p_.noise_density / std::sqrt(p_.calibration_s));
}

void Gyro::update(double dtheta_rad, double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double w = dtheta_rad / dt_s;
  if (exact_) {
    rate_ = w;
  } else {
    const double a = std::exp(-dt_s / p_.bias_correlation_s);
    wander_ = a * wander_ + rng_.normal(0.0, p_.bias_instability_radps *
                                                 std::sqrt(1.0 - a * a));
    rate_ = w * (1.0 + scale_) + bias0_ + wander_ +
            rng_.normal(0.0, p_.noise_density / std::sqrt(dt_s));
  }
  yaw_ += rate_ * dt_s;
}

}  // namespace formsim::sensors
