#include "formsim/physics/burger.h"

#include <algorithm>
#include <cmath>

namespace formsim::physics {

void BurgerParams::visit(params::Visitor& v) {
  const auto pos = params::Range::positive();
  v.choice("model", model, {"lean", "hinged"},
           "ODE Burger model: lean (1 body, wheel contacts with surface "
           "motion) or hinged (wheel bodies on motorised hinges)");
  v.real("wheel_radius_m", wheel_radius_m, "m", "drive wheel radius", pos);
  v.real("wheel_separation_m", wheel_separation_m, "m",
         "distance between the wheel contact points", pos);
  v.real("wheel_width_m", wheel_width_m, "m", "wheel width", pos);
  v.real("wheel_mass_kg", wheel_mass_kg, "kg", "mass of one wheel", pos);
  v.real("length_m", length_m, "m", "footprint length (x)", pos);
  v.real("width_m", width_m, "m", "footprint width (y), wheels included", pos);
  v.real("height_m", height_m, "m", "overall height", pos);
  v.real("mass_kg", mass_kg, "kg", "total mass, wheels included", pos);
  v.real("chassis_x_m", chassis_x_m, "m",
         "footprint centre ahead of the wheel axle (negative: behind)");
  v.real("com_height_m", com_height_m, "m", "centre of mass above ground", pos);
  v.real("caster_x_m", caster_x_m, "m",
         "caster ball ahead of the wheel axle (negative: behind)");
  v.real("caster_radius_m", caster_radius_m, "m", "caster ball radius", pos);
  v.real("max_wheel_radps", max_wheel_radps, "rad/s",
         "wheel speed limit (0.22 m/s / 0.033 m)", pos);
  v.real("max_wheel_accel_radps2", max_wheel_accel_radps2, "rad/s^2",
         "ODE: the wheel servo's setpoint follows a new command at most this "
         "fast (a motor acceleration profile); 0: at once",
         params::Range::nonNegative());
  v.real("max_wheel_torque_Nm", max_wheel_torque_Nm, "N m",
         "motor torque limit of each wheel", pos);
  v.real("wheel_friction", wheel_friction, "-",
         "wheel-ground Coulomb friction coefficient (lower: more slip)",
         params::Range::nonNegative());
  v.real("caster_friction", caster_friction, "-",
         "caster-ground friction coefficient", params::Range::nonNegative());
  v.real("body_friction", body_friction, "-",
         "friction of the chassis against walls and robots",
         params::Range::nonNegative());
  v.real("encoder_ticks_per_rev", encoder_ticks_per_rev, "ticks/rev",
         "wheel encoder resolution", params::Range::atLeast(1.0));
}

double BurgerParams::footprintRadius() const {
  return std::hypot(0.5 * length_m, 0.5 * width_m);
}

WheelSpeeds twistToWheels(const Twist2& u, double r, double b) {
  return {(u.v - 0.5 * b * u.w) / r, (u.v + 0.5 * b * u.w) / r};
}

Twist2 wheelsToTwist(const WheelSpeeds& s, double r, double b) {
  return {0.5 * r * (s.right_radps + s.left_radps),
          r * (s.right_radps - s.left_radps) / b};
}

WheelSpeeds clampWheels(const WheelSpeeds& s, double max_radps) {
  const double m = std::max(std::abs(s.left_radps), std::abs(s.right_radps));
  if (m <= max_radps || m == 0.0) return s;
  const double k = max_radps / m;
  return {k * s.left_radps, k * s.right_radps};
}

}  // namespace formsim::physics
