#include "formsim/nav/trajectory.h"

#include <cmath>
#include <stdexcept>

#include "formsim/core/angles.h"

namespace formsim::nav {

const std::vector<std::string>& trajectoryNames() {
  static const std::vector<std::string> names{"constant", "rounded", "s_shape"};
  return names;
}

const std::vector<std::string>& leaderDriverNames() {
  static const std::vector<std::string> names = [] {
    auto n = trajectoryNames();
    n.push_back(kReactiveNavDriver);
    return n;
  }();
  return names;
}

void TrajectoryParams::visit(params::Visitor& v) {
  v.choice("driver", driver, leaderDriverNames(),
           "leader driver: an open-loop trajectory (constant twist, stadium "
           "loop, weaving S) or MRPT's reactive navigator through waypoints");
  v.real("v_mps", v_mps, "m/s", "leader cruise speed");
  v.real("w_radps", w_radps, "rad/s", "yaw rate of the constant driver");
  v.real("turn_radius_m", turn_radius_m, "m",
         "radius of the rounded loop's half circles",
         params::Range::positive());
  v.real("straight_m", straight_m, "m",
         "length of the rounded loop's straights",
         params::Range::nonNegative());
  v.real("s_period_s", s_period_s, "s", "period of the S weave",
         params::Range::positive());
  v.real("s_amplitude_radps", s_amplitude_radps, "rad/s",
         "yaw-rate amplitude of the S weave");
  v.real("start_delay_s", start_delay_s, "s",
         "time the leader waits at rest before driving",
         params::Range::nonNegative());
}

Twist2 trajectoryTwist(const TrajectoryParams& p, double t_s) {
  const double t = t_s - p.start_delay_s;
  if (t < 0.0) return {0.0, 0.0};
  if (p.driver == "constant") return {p.v_mps, p.w_radps};
  if (p.driver == "s_shape")
    return {p.v_mps, p.s_amplitude_radps * std::sin(kTwoPi * t / p.s_period_s)};
  if (p.driver == "rounded") {
    if (p.v_mps == 0.0) return {0.0, 0.0};
    const double speed = std::abs(p.v_mps);
    const double t_straight = p.straight_m / speed;
    const double t_turn = kPi * p.turn_radius_m / speed;
    const double half = t_straight + t_turn;
    const double phase = std::fmod(t, half);
    if (phase < t_straight) return {p.v_mps, 0.0};
    return {p.v_mps, speed / p.turn_radius_m};
  }
  throw std::invalid_argument("unknown trajectory driver '" + p.driver + "'");
}

}  // namespace formsim::nav
