#include "formsim/physics/true_wheels.h"

#include "formsim/core/error.h"

namespace formsim::physics {

TrueWheelsBackend::TrueWheelsBackend(std::unique_ptr<Backend> plant,
                                     std::vector<WheelErrors> errors,
                                     double separation_m)
    : BackendDecorator(std::move(plant)),
      errors_(std::move(errors)),
      b_(separation_m) {
  FORMSIM_CHECK(errors_.size() == robotCount(), "one WheelErrors per robot");
  FORMSIM_CHECK(b_ > 0.0, "wheel separation must be > 0");
}

Twist2 TrueWheelsBackend::plantCommand(std::size_t i, const Twist2& u) const {
  const WheelErrors& e = errors_[i];
  if (!e.any()) return u;
  // The firmware's rim speeds on the nominal wheels, then the true rims.
  const double l = (u.v - 0.5 * b_ * u.w) * (1.0 + e.left_radius);
  const double r = (u.v + 0.5 * b_ * u.w) * (1.0 + e.right_radius);
  return {0.5 * (l + r), (r - l) / (b_ * (1.0 + e.separation))};
}

WheelAngles TrueWheelsBackend::wheelAngles(std::size_t i) const {
  const WheelAngles a = plant().wheelAngles(i);
  const WheelErrors& e = errors_[i];
  if (!e.any()) return a;
  // Over the nominal radius: advance (a_l + a_r)/2, turn times b/2
  // (a_r - a_l)/2; the true rims travel advance -+ turn (1 + e_b), each
  // wheel turning that over its own radius.
  const double advance = 0.5 * (a.left_rad + a.right_rad);
  const double turn = 0.5 * (a.right_rad - a.left_rad) * (1.0 + e.separation);
  return {(advance - turn) / (1.0 + e.left_radius),
          (advance + turn) / (1.0 + e.right_radius)};
}

}  // namespace formsim::physics
