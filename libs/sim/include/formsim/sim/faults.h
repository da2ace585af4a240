// formsim sim: plant faults ([faults] section).
//
// Three faults, each on a list of robots ('leader', follower names, 'all'):
//
//  - Wheel model mismatch (mismatch_robots): the robot's own model of its
//    wheels - what its drive uses to turn a twist command into wheel speeds
//    and what its odometry integrates the encoders with - believes a wheel
//    radius r (1 + wheel_radius_error) and a wheel separation
//    b (1 + wheel_separation_error), while the plant has the true r, b
//    ([burger]). A command (v, w) then drives the plant at
//    (v / (1 + e_r), w (1 + e_b) / (1 + e_r)), and the odometry, reading
//    the true wheel rotation with the wrong model, sees exactly (v, w): the
//    robot believes it does what it was told and drifts. [odometry]
//    wheel_radius_m / wheel_separation_m stay an odometry-only calibration
//    on top (the errors scale them too).
//  - Wheel slip (slip_robots, backend = ode only): from slip_start_s for
//    slip_duration_s the wheel-ground friction of those robots is slip_mu
//    instead of [burger] wheel_friction: traction and lateral grip drop, the
//    wheels spin (the encoders count it) and the odometry drifts. The
//    kinematic backend has no friction; a slip there is an input error
//    rather than an invented speed scale.
//  - Stall (stall_robots): from stall_start_s for stall_duration_s the plant
//    ignores those robots' commands and holds their wheels (stuck against
//    an obstacle with the motors blocked): the robot stops, its encoders
//    with it. Its controller keeps running, so its error grows and must
//    recover afterwards.
//
// The faults sit between the controllers and the plant: FaultyBackend wraps
// the real backend, so the simulation loop and the leader driver set
// commands as usual. Windows switch at control ticks (setTime()).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/physics/backend_decorator.h"

namespace formsim::sim {

struct FaultParams {
  double wheel_radius_error = 0.0;      ///< e_r [-]
  double wheel_separation_error = 0.0;  ///< e_b [-]
  std::vector<std::string> mismatch_robots{"all"};
  std::vector<std::string> slip_robots;  ///< none by default
  double slip_start_s = 0.0;
  double slip_duration_s = 0.0;
  double slip_mu = 0.05;
  std::vector<std::string> stall_robots;  ///< none by default
  double stall_start_s = 0.0;
  double stall_duration_s = 0.0;
  void visit(params::Visitor& v);

  bool mismatch() const {
    return wheel_radius_error != 0.0 || wheel_separation_error != 0.0;
  }
  bool slip() const { return !slip_robots.empty() && slip_duration_s > 0.0; }
  bool stall() const { return !stall_robots.empty() && stall_duration_s > 0.0; }
  bool any() const { return mismatch() || slip() || stall(); }
};

/// Per-robot faults, resolved to backend indices.
struct RobotFaults {
  bool mismatch = false;
  bool slip = false;
  bool stall = false;
};

/// The plant as the controllers meet it: forwards to `plant`, scaling
/// commands of mismatched robots, ignoring those of stalled ones, and
/// changing friction at the slip window's edges.
class FaultyBackend final : public physics::BackendDecorator {
 public:
  /// `robots[i]` says which faults hit robot i; `nominal_mu` is the
  /// friction restored after a slip. Robots are those already in `plant`
  /// (add none through this wrapper).
  FaultyBackend(std::unique_ptr<physics::Backend> plant, const FaultParams& p,
                std::vector<RobotFaults> robots, double nominal_mu);

  /// Switches the fault windows for tick time t_s (call once per tick,
  /// before the commands).
  void setTime(double t_s);
  bool stalled(std::size_t i) const;
  bool slipping(std::size_t i) const;
  /// The twist the plant is asked for when the robot's drive gets u.
  Twist2 plantCommand(std::size_t i, const Twist2& u) const;

  void setCommand(std::size_t i, const Twist2& u) override;

 private:
  FaultParams p_;
  std::vector<RobotFaults> robots_;
  std::vector<Twist2> cmd_;  ///< last command each robot's drive got
  double nominal_mu_;
  double v_scale_ = 1.0, w_scale_ = 1.0;
  bool stall_on_ = false, slip_on_ = false;
};

}  // namespace formsim::sim
