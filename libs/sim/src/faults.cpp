#include "formsim/sim/faults.h"

#include "formsim/core/error.h"

namespace formsim::sim {

void FaultParams::visit(params::Visitor& v) {
  const auto nn = params::Range::nonNegative();
  v.real("wheel_radius_error", wheel_radius_error, "-",
         "relative error e_r of the wheel radius the robot's drive and "
         "odometry believe: r (1 + e_r), the plant has r",
         params::Range::open(-0.5, 0.5));
  v.real("wheel_separation_error", wheel_separation_error, "-",
         "relative error e_b of the wheel separation the robot believes: "
         "b (1 + e_b)",
         params::Range::open(-0.5, 0.5));
  v.textList("mismatch_robots", mismatch_robots,
             "robots with the wheel model errors: names, 'leader', 'all'");
  v.textList("slip_robots", slip_robots,
             "robots whose wheels slip in the slip window (backend = ode): "
             "names, 'leader', 'all'; empty: none");
  v.real("slip_start_s", slip_start_s, "s", "start of the slip window", nn);
  v.real("slip_duration_s", slip_duration_s, "s", "length of the slip window",
         nn);
  v.real("slip_mu", slip_mu, "-",
         "wheel-ground friction in the slip window (nominal: [burger] "
         "wheel_friction)",
         nn);
  v.textList("stall_robots", stall_robots,
             "robots held in place, commands ignored, in the stall window: "
             "names, 'leader', 'all'; empty: none");
  v.real("stall_start_s", stall_start_s, "s", "start of the stall window", nn);
  v.real("stall_duration_s", stall_duration_s, "s",
         "length of the stall window", nn);
}

FaultyBackend::FaultyBackend(std::unique_ptr<physics::Backend> plant,
                             const FaultParams& p,
                             std::vector<RobotFaults> robots, double nominal_mu)
    : physics::BackendDecorator(std::move(plant)),
      p_(p),
      robots_(std::move(robots)),
      cmd_(robots_.size()),
      nominal_mu_(nominal_mu) {
  FORMSIM_CHECK(robots_.size() == robotCount(), "one RobotFaults per robot");
  // Drive with radius r' = r (1 + e_r), separation b' = b (1 + e_b): wheel
  // speeds (v -+ w b'/2) / r' on wheels of radius r, separation b, give
  // v r / r' and w (r / r') (b' / b).
  v_scale_ = 1.0 / (1.0 + p.wheel_radius_error);
  w_scale_ = (1.0 + p.wheel_separation_error) / (1.0 + p.wheel_radius_error);
}

namespace {
/// t in [start, start + duration), tick times rounded.
bool inWindow(double t, double start, double duration) {
  constexpr double eps = 1e-9;
  return duration > 0.0 && t >= start - eps && t < start + duration - eps;
}
}  // namespace

void FaultyBackend::setTime(double t_s) {
  const bool stall = inWindow(t_s, p_.stall_start_s, p_.stall_duration_s);
  const bool slip = inWindow(t_s, p_.slip_start_s, p_.slip_duration_s);
  if (slip != slip_on_) {
    for (std::size_t i = 0; i < robots_.size(); ++i)
      if (robots_[i].slip)
        FORMSIM_CHECK(
            plant().setWheelFriction(i, slip ? p_.slip_mu : nominal_mu_),
            "slip on a backend without friction");
    slip_on_ = slip;
  }
  if (stall != stall_on_) {
    stall_on_ = stall;
    for (std::size_t i = 0; i < robots_.size(); ++i)
      if (robots_[i].stall) plant().setCommand(i, plantCommand(i, cmd_[i]));
  }
}

bool FaultyBackend::stalled(std::size_t i) const {
  return stall_on_ && robots_[i].stall;
}

bool FaultyBackend::slipping(std::size_t i) const {
  return slip_on_ && robots_[i].slip;
}

Twist2 FaultyBackend::plantCommand(std::size_t i, const Twist2& u) const {
  if (stalled(i)) return {0.0, 0.0};
  if (robots_[i].mismatch) return {u.v * v_scale_, u.w * w_scale_};
  return u;
}

void FaultyBackend::setCommand(std::size_t i, const Twist2& u) {
  FORMSIM_CHECK(i < cmd_.size(), "robot index out of range");
  cmd_[i] = u;
  plant().setCommand(i, plantCommand(i, u));
}

}  // namespace formsim::sim
