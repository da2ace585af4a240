// formsim sim: the fixed-step orchestrator.
//
// One control tick at t_k = k / control_rate_hz, in this fixed order (every
// robot's ground truth is read once, at the start of the tick):
//  0. fault windows switch ([faults]); every robot's gyro and odometry
//     integrate the tick since t_k-1 (for the robots whose odometry is
//     read); the lasers scan if due; every robot's localization updates
//     (the particle filters with their scans: localization_stage.h) and is
//     compared with ground truth; if a broadcast is due, each robot that
//     others follow takes its state (its estimate or its odometry pose, and
//     its mean wheel speeds since its last broadcast; or ground truth,
//     [link] state_source);
//  1. the leader's driver sets its twist command for [t_k, t_k+1);
//  2. followers, leaders before their followers (chains and trees), each:
//     its leader's broadcast, if due, enters its link (noise, loss, delay:
//     formsim/sensors/link.h); every message arrived by t_k is fused in
//     stamp order (or the estimator predicts); it computes its tracking
//     error from the estimate and its own pose (odometry or ground truth,
//     pose_source), runs its control law and command filters and sets its
//     command (which a fault may scale or ignore on its way to the plant);
//  3. metrics are taken on ground truth and observers are told;
//  4. the backend advances one control period (sub-stepping at its physics
//     step).
// Nothing depends on wall time or on thread scheduling: the same scenario
// and seed give the same numbers.
#pragma once

#include <csignal>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formsim/formation/estimator.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/physics/backend.h"
#include "formsim/sensors/laser.h"
#include "formsim/sensors/odometry.h"
#include "formsim/sim/scenario.h"

namespace formsim::physics {
class Backend;
struct Collision;
}  // namespace formsim::physics
namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::sim {

/// A robot of the simulation: its index in the backend and in every
/// per-robot vector of a TickView. The leader is kLeaderId; followers come
/// after it in [scenario] followers order (Simulation::robotOf), then the
/// extra leaders in [scenario] extra_leaders order.
struct RobotId {
  std::size_t index = 0;
  friend bool operator==(RobotId a, RobotId b) { return a.index == b.index; }
  friend bool operator!=(RobotId a, RobotId b) { return a.index != b.index; }
};
inline constexpr RobotId kLeaderId{0};

/// One follower at one control tick.
struct FollowerSample {
  std::size_t follower = 0;  ///< index into Scenario::followers
  RobotId robot;             ///< the follower's robot
  RobotId leader;            ///< the robot it follows
  double x_e_m = 0.0, y_e_m = 0.0, error_m = 0.0;  ///< ground truth
  double theta_e_rad = 0.0;  ///< heading error thL - thF (ground truth)
  double separation_m = 0.0, bearing_rad = 0.0;  ///< ground truth
  Twist2 command;                                ///< filtered, sent
  bool estimate_valid = false;
  formation::LeaderState estimate;  ///< its estimate of its leader
  /// The metrics' target: its slot's desired point in W (ground truth).
  Point2 slot_W;
  /// Its link from its leader: send stamp of the newest message received
  /// so far (NaN: none yet), messages sent and lost so far.
  double link_stamp_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t link_sent = 0, link_lost = 0;
};

/// Everything observers see at one control tick.
struct TickView {
  double t_s = 0.0;
  /// Ground truth of every robot, indexed by RobotId::index.
  const std::vector<Pose2>* poses = nullptr;
  const std::vector<Twist2>* twists = nullptr;
  /// Odometry pose of every robot, same indexing.
  const std::vector<Pose2>* odometry = nullptr;
  const std::vector<FollowerSample>* followers = nullptr;
  /// Laser scans taken at this tick (empty on most ticks).
  const std::vector<sensors::LaserScan>* scans = nullptr;
  /// Per robot: its odometry (encoder ticks, speeds) for logging.
  const std::vector<sensors::WheelOdometry>* odometry_state = nullptr;
  /// Per robot: what it believes its pose is (its localization: pf,
  /// odometry or ground truth), same indexing.
  const std::vector<Pose2>* estimates = nullptr;
  /// Per robot: its gyro's last sample [rad/s] and integrated yaw [rad].
  const std::vector<double>* gyro_rate = nullptr;
  const std::vector<double>* gyro_yaw = nullptr;
};

/// A robot's localization becoming lost or found again.
struct LocalizationEvent {
  double t_s = 0.0;
  std::string robot;
  bool lost = true;       ///< lost; false: recovered
  double error_m = 0.0;   ///< its estimate's true position error then [m]
  double spread_m = 0.0;  ///< pf: its particles' xy std then [m]
};

/// How well one robot knew where it was (ground truth against its
/// estimate, every control tick).
struct LocalizationResult {
  std::string robot;
  std::string method;  ///< pf | odometry | ground_truth
  double rms_m = 0.0, max_m = 0.0, final_m = 0.0;  ///< position error
  double rms_heading_rad = 0.0, max_heading_rad = 0.0;
  std::size_t lost = 0;      ///< times it became lost
  double lost_time_s = 0.0;  ///< time spent lost [s]
  bool lost_at_end = false;
  std::size_t updates = 0;        ///< pf: filter updates
  double mean_particles = 0.0;    ///< pf: over its updates
  std::size_t max_particles = 0;  ///< pf: the most it used
  double final_spread_m = 0.0;    ///< pf: particles' xy std at the end
};

/// One follower's figures over a run: what summary.json and formsim-sweep
/// report (serialised once, formsim/io/results.h).
struct FollowerResult {
  std::string name, leader, controller, estimator;
  double settle_threshold_m = 0.0;
  std::optional<double> settle_time_s;  ///< none if never settled
  double rms_error_m = 0.0;             ///< over the whole run
  double steady_rms_error_m = 0.0;      ///< from settle time on (or NaN)
  double max_error_m = 0.0;
  double final_error_m = 0.0;
  double rms_heading_error_rad = 0.0;         ///< theta_e over the run
  double steady_rms_heading_error_rad = 0.0;  ///< from settle time (or NaN)
  /// Smallest distance from the footprint's circumscribed circle to a wall
  /// or another robot's circle over the run [m], sampled at [metrics]
  /// clearance_rate_hz; +inf (null in JSON) if no robot came within 1 m and
  /// there are no walls. The smaller of the two below.
  double min_clearance_m = 0.0;
  double min_wall_clearance_m = 0.0;   ///< to walls (+inf: none)
  double min_robot_clearance_m = 0.0;  ///< to robots within 1 m (+inf: none)
  std::size_t collisions = 0;  ///< collisions it took part in (backend = ode)
  /// Time in spells of error > [metrics] stuck_error_m that lasted longer
  /// than stuck_after_s, each spell counted whole [s] (ground truth).
  double stuck_time_s = 0.0;
  /// Deadlocks its avoidance filters detected (DeadlockEvent) and the
  /// time they held it [s] (0 without an avoidance filter).
  std::size_t deadlocks = 0;
  double deadlock_time_s = 0.0;
};

/// An avoidance filter holding its follower back: the filtered speed below
/// the filter's stuck_speed_mps while the law asked for more, for longer
/// than its stuck_time_s (then the filter's escape rule starts).
struct DeadlockEvent {
  double t_s = 0.0;              ///< when "stuck" was declared [s]
  double blocked_since_s = 0.0;  ///< when the follower stopped moving [s]
  std::string follower, filter;
  /// How long it stayed stuck after t_s [s]; -1: still stuck at the end.
  double duration_s = -1.0;
  Pose2 pose;            ///< where (ground truth)
  double error_m = 0.0;  ///< its tracking error then [m]
};

/// A formation switching shape.
struct ShapeEvent {
  double t_s = 0.0;
  std::string reason;         ///< schedule | narrow | wide
  std::string from, to;       ///< shape names ("" = the followers' own slots)
  double free_width_m = 0.0;  ///< narrow / wide: the width measured [m]
};

/// What a leader did.
struct LeaderResult {
  std::string name;                 ///< "leader" or an extra leader's
  std::string driver;               ///< [leader] driver
  double path_length_m = 0.0;       ///< ground-truth distance driven [m]
  std::size_t waypoints_total = 0;  ///< reactive_nav: waypoints given
  /// reactive_nav: reached as the navigator believes (its estimate came
  /// within nav_tolerance_m)
  std::size_t waypoints_reached = 0;
  /// reactive_nav: reached as ground truth shows (the robot truly came
  /// within nav_tolerance_m + [metrics] waypoint_margin_m at some time),
  /// and each waypoint's closest true approach [m]
  std::size_t waypoints_reached_truth = 0;
  std::vector<double> waypoint_closest_m;
  /// reactive_nav: the distance within which ground truth counts a
  /// waypoint reached (nav_tolerance_m + [metrics] waypoint_margin_m) [m]
  double waypoint_truth_tolerance_m = 0.0;
  bool navigation_finished = false;  ///< reactive_nav: sequence done
  bool navigation_failed = false;    ///< reactive_nav: ended in error
  /// reactive_nav: why navigation failed (empty if it did not).
  std::string navigation_failure;
  std::size_t waypoints_skipped = 0;  ///< reactive_nav: given up on, skipped
  std::size_t collisions = 0;         ///< collisions it took part in
  /// reactive_nav: when the sequence was done [s] (none if never).
  std::optional<double> navigation_finished_at_s;
  std::vector<nav::NavEvent> events;  ///< reactive_nav: MRPT's events
};

struct Result {
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;
  std::size_t ticks = 0;
  std::size_t collisions = 0;
  bool collisions_modelled = false;
  /// Deepest chassis contact of the run (the collider's penetration) [m].
  double max_penetration_m = 0.0;
  /// Robot-steps the rigid-body solver (ODE) stepped, of all [-]: the rest
  /// rolled freely in closed form ([ode] free_rolling).
  double solver_share = 0.0;
  std::vector<ShapeEvent> shape_events;  ///< [formation] schedule switches
  std::vector<DeadlockEvent> deadlocks;  ///< in time order
  /// Every collision: onset, who, what (a wall or a robot), how long.
  std::vector<physics::Collision> collision_log;
  std::vector<FollowerResult> followers;
  /// Every robot whose estimate was used (or observed), robot order.
  std::vector<LocalizationResult> localization;
  std::vector<LocalizationEvent> localization_events;  ///< in time order
  LeaderResult leader;
  /// [scenario] extra_leaders, in that order.
  std::vector<LeaderResult> extra_leaders;
  /// Every leader: &leader, then the extra leaders.
  std::vector<const LeaderResult*> leaders() const {
    std::vector<const LeaderResult*> all{&leader};
    for (const LeaderResult& l : extra_leaders) all.push_back(&l);
    return all;
  }
  /// The stop flag was set (setStopFlag): the run ended after the tick at
  /// sim_time_s.
  bool interrupted = false;
  /// Why the run stopped before its duration, if it did: "interrupted", or
  /// "non-finite state of robot <name> at t = <t> s" (then sim_time_s is
  /// the last tick with every state finite).
  std::string stopped;
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void onTick(const TickView& tick) = 0;
};

class Simulation {
 public:
  /// Builds robots, estimators and controllers; `seed` is the master seed.
  explicit Simulation(const Scenario& sc);
  ~Simulation();

  /// Observers are told about every tick; none by default (fast path).
  void addObserver(Observer* o);
  /// Called about every 1 % of sim time with (t_s, duration_s).
  void setProgress(std::function<void(double, double)> fn);
  /// The run ends after the tick during which *flag becomes non-zero (set by
  /// a signal handler); null: never.
  void setStopFlag(const volatile std::sig_atomic_t* flag);

  Result run();

  /// Robot names, indexed by RobotId::index: "leader", the followers, then
  /// the extra leaders.
  std::vector<std::string> robotNames() const;
  /// The robot of follower `i` (index into Scenario::followers).
  static RobotId robotOf(std::size_t follower) { return {follower + 1}; }
  /// The world the robots drive in, or null (an endless floor).
  const world::OccupancyWorld* world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::sim
