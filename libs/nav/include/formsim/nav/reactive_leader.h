// formsim nav: the leader driven by MRPT's reactive navigator.
//
// ReactiveLeader runs mrpt::nav::CReactiveNavigationSystem (TP-space PTGs,
// a holonomic method in TP-space, MRPT's waypoint sequencing) over a
// SimulatedRobot: the navigator reads the robot's noisy odometry pose and
// speeds and its laser obstacles, and sends the velocity commands. The
// navigator's own parameters (PTGs, holonomic method, speed limits) are an
// MRPT-format .ini, by default share/formsim/reactive_nav_burger.ini (PTGs
// for a Burger: 0.22 m/s, 2.84 rad/s, 3.5 m laser range); the robot's
// collision shape is set from the Burger's footprint plus a margin.
// Waypoints come from the scenario ([leader] nav_waypoints_m) in W and are
// handed to the navigator as one MRPT waypoint sequence; each is reached
// within nav_tolerance_m (MRPT checks it against the odometry pose, so
// odometry drift shows as a true miss). A leg longer than nav_max_leg_m is
// split into equal sub-legs by intermediate waypoints (reached within
// max(nav_tolerance_m, 0.25 nav_max_leg_m), never reported): MRPT's PTGs
// only see targets within their refDistance, and a farther target makes
// the navigator weave or turn away (docs/navigation.md has the figures).
//
// Every waypoint must be reached within nav_waypoint_timeout_s of becoming
// the target (0: 30 s + 3 times the straight-line time at the navigator's
// top speed). A waypoint that times out, or that MRPT gives up on (its
// navigation error: "way seems blocked"), is skipped if
// nav_skip_unreachable (the navigator goes on with the next one), else the
// navigation fails with that reason and the leader stops.
//
// Events are reported per waypoint of the scenario (index into
// nav_waypoints_m pairs; way_seems_blocked and the like carry the current
// target's index) and, if streamEventsTo() names a stream, printed there
// as they happen with their sim time; an event repeated back to back is
// printed once and then as one line with its count when something else
// happens (or the run ends).
//
// The navigator steps at nav_rate_hz on the sim clock, with mrpt::Clock
// switched to sim time (ScopedSimClock), so navigation is deterministic.
// PTG collision grids are computed at start-up and never cached on disk
// (MRPT would write ReacNavGrid_*.dat.gz files into a directory).
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/core/schedule.h"

namespace formsim::nav {

class SimulatedRobot;
struct NavEvent;

struct ReactiveNavParams {
  /// Waypoints in W: x1 y1 x2 y2 ... [m]
  std::vector<double> waypoints_m;
  double tolerance_m = 0.25;  ///< a waypoint is reached within this [m]
  double rate_hz = 10.0;      ///< navigator steps per second [Hz]
  /// MRPT reactive-navigation .ini; empty: the shipped Burger config.
  std::string config;
  double margin_m = 0.02;  ///< added around the footprint for the PTGs [m]
  /// A waypoint not reached within this time of becoming the target is
  /// given up on; 0: automatic (see above) [s]
  double waypoint_timeout_s = 0.0;
  bool skip_unreachable = false;  ///< skip it (true) or fail the navigation
  double max_leg_m = 2.0;         ///< longer legs are split; 0: never [m]
  /// The leader's top speed: the navigator's commands are limited to it
  /// (slower than the followers' top speed, they can catch up); 0: the
  /// navigator config's robotMax_V_mps [m/s].
  double max_v_mps = 0.0;
  void visit(params::Visitor& v);
};

/// Where ReactiveLeaders print their events as they happen (null: nowhere,
/// the default). Process-wide, like MRPT's clock (sim_clock.h).
void streamEventsTo(std::FILE* stream);
/// The stream streamEventsTo() named (null: none): other events of a run
/// (localization) are printed there too.
std::FILE* eventStream();

/// The robot's footprint for the navigator: a rectangle of `length_m` x
/// `width_m` centred `centre_x_m` ahead of the robot frame, grown by
/// `margin_m`.
struct NavFootprint {
  double length_m = 0.138, width_m = 0.178, centre_x_m = -0.032;
};

/// The shipped navigator config (share/formsim/reactive_nav_burger.ini):
/// in formsim::shareDir() ($FORMSIM_SHARE_DIR if set, else found next to
/// the executable: formsim/core/share.h).
std::string defaultNavConfigPath();

class ReactiveLeader {
 public:
  /// Loads `config_path` (an MRPT reactive-navigation .ini), builds the
  /// PTGs and starts navigating through the waypoints. Throws InputError
  /// naming the file if MRPT rejects the config.
  ReactiveLeader(SimulatedRobot& robot, const ReactiveNavParams& p,
                 const std::string& config_path, const NavFootprint& shape);
  ~ReactiveLeader();

  /// Called at every control tick t_s; runs a navigation step when one is
  /// due (t_s on the sim clock; the robot adapter reads the same clock).
  void tick(double t_s);

  std::size_t waypointsTotal() const;
  /// Waypoints physically reached so far (skipped ones not counted).
  std::size_t waypointsReached() const;
  /// Waypoints given up on and skipped (nav_skip_unreachable).
  std::size_t waypointsSkipped() const;
  /// True once the sequence is done (every waypoint reached or skipped) or
  /// the navigation failed.
  bool finished() const;
  /// True if the navigation failed (a waypoint not skipped could not be
  /// reached); failure() says why.
  bool failed() const;
  const std::string& failure() const;
  /// The events so far, per scenario waypoint (see above).
  const std::vector<NavEvent>& events() const;
  /// Prints a pending collapsed repeat to the event stream (the run's end).
  void flushEvents();
  /// The robot's name on the event stream ("leader" unless set).
  void setName(const std::string& name);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::nav
