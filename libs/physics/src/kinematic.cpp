#include "formsim/physics/kinematic.h"

#include <cmath>

#include "formsim/core/error.h"
#include "formsim/core/unicycle.h"

namespace formsim::physics {

KinematicBackend::KinematicBackend(const BurgerParams& burger)
    : r_(burger.wheel_radius_m), b_(burger.wheel_separation_m) {}

std::size_t KinematicBackend::addRobot(const Pose2& X_W0) {
  x_.push_back(X_W0.x);
  y_.push_back(X_W0.y);
  th_.push_back(wrapToPi(X_W0.theta));
  c_.push_back(std::cos(th_.back()));
  s_.push_back(std::sin(th_.back()));
  v_.push_back(0.0);
  w_.push_back(0.0);
  wl_.push_back(0.0);
  wr_.push_back(0.0);
  return x_.size() - 1;
}

void KinematicBackend::setCommand(std::size_t i, const Twist2& u) {
  FORMSIM_CHECK(i < x_.size(), "robot index out of range");
  v_[i] = u.v;
  w_[i] = u.w;
}

void KinematicBackend::advance(double dt_s) {
  FORMSIM_CHECK(dt_s > 0.0, "advance needs dt > 0");
  const std::size_t n = x_.size();
  const double half_b = 0.5 * b_, inv_r = 1.0 / r_;
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2 p = integrateUnicycle({x_[i], y_[i], th_[i]}, c_[i], s_[i],
                                      {v_[i], w_[i]}, dt_s);
    x_[i] = p.x;
    y_[i] = p.y;
    if (p.theta != th_[i]) {
      c_[i] = std::cos(p.theta);
      s_[i] = std::sin(p.theta);
    }
    th_[i] = p.theta;
    wl_[i] += (v_[i] - half_b * w_[i]) * inv_r * dt_s;
    wr_[i] += (v_[i] + half_b * w_[i]) * inv_r * dt_s;
  }
}

Pose2 KinematicBackend::pose(std::size_t i) const {
  return {x_[i], y_[i], th_[i]};
}

Twist2 KinematicBackend::twist(std::size_t i) const { return {v_[i], w_[i]}; }

WheelAngles KinematicBackend::wheelAngles(std::size_t i) const {
  return {wl_[i], wr_[i]};
}

}  // namespace formsim::physics
