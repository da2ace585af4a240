// formsim nav: open-loop trajectory drivers for the leader.
//
// A driver turns sim time into the leader's twist command. The trajectories
// are defined by their twist profiles, so they run unchanged on the
// kinematic and the ODE backend (on ODE the path is what the Burger's wheels
// make of them):
//  - constant: v, w held (the thesis's MATLAB case, v = 1.25, w = 0.4);
//  - rounded:  a stadium loop, the thesis's "rounded shape" (IV.4.2.a):
//              straight_m at v, a half circle of turn_radius_m to the left,
//              straight_m, a half circle, repeat;
//  - s_shape:  w(t) = s_amplitude_radps sin(2 pi t / s_period_s) at speed v,
//              a weaving S path (IV.4.2.b); the heading swings between its
//              start value and start + s_amplitude_radps s_period_s / pi.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"

namespace formsim::nav {

struct TrajectoryParams {
  std::string driver = "rounded";   ///< constant|rounded|s_shape|reactive_nav
  double v_mps = 0.12;              ///< cruise speed [m/s]
  double w_radps = 0.0;             ///< yaw rate of `constant` [rad/s]
  double turn_radius_m = 2.5;       ///< half-circle radius of `rounded` [m]
  double straight_m = 3.0;          ///< straight length of `rounded` [m]
  double s_period_s = 120.0;        ///< period of `s_shape` [s]
  double s_amplitude_radps = 0.05;  ///< yaw-rate amplitude of `s_shape`
  double start_delay_s = 0.0;       ///< leader waits this long at rest [s]
  void visit(params::Visitor& v);
};

/// The open-loop trajectory names.
const std::vector<std::string>& trajectoryNames();
/// Every leader driver: the trajectories and "reactive_nav" (MRPT's
/// reactive navigator through waypoints, see reactive_leader.h).
const std::vector<std::string>& leaderDriverNames();
inline constexpr const char* kReactiveNavDriver = "reactive_nav";

/// The leader's twist at time t_s [s] for trajectory `p` (pure function).
Twist2 trajectoryTwist(const TrajectoryParams& p, double t_s);

}  // namespace formsim::nav
