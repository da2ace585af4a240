// formsim sim: a scenario, as loaded from its .ini.
//
// Sections (see config/reference.ini, generated from these structs):
//   [scenario]  duration, seed, backend, rates, the list of followers
//   [leader]    start pose and trajectory driver
//   [<name>]    one per follower listed in [scenario] followers: start pose,
//               its leader (the leader or another follower: chains and
//               trees; a second one for two-leader laws), slot, controller,
//               estimator and command filters by name
//   [link]      the leader-state broadcast: rate, noise, latency, loss
//   [faults]    wheel-model mismatch, wheel slip, stalled robots
//   one section per registered controller, command filter and estimator
//               with parameters (formsim/formation/registry.h)
//   [metrics]   settle threshold
//   [burger] [ode]  the robot model and the ODE solver (backend = ode)
//   [odometry]  wheel odometry and its MRPT motion-model noise
//   [laser]     the LDS-01 laser: who carries one, rate, beams, noise
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/formation/registry.h"
#include "formsim/formation/slot.h"
#include "formsim/localization/params.h"
#include "formsim/nav/reactive_leader.h"
#include "formsim/nav/trajectory.h"
#include "formsim/physics/burger.h"
#include "formsim/physics/ode_backend.h"
#include "formsim/sensors/gyro.h"
#include "formsim/sensors/laser.h"
#include "formsim/sensors/link.h"
#include "formsim/sensors/odometry.h"
#include "formsim/sim/clutter.h"
#include "formsim/sim/faults.h"

namespace formsim::config {
class IniDocument;
class IniWriter;
}  // namespace formsim::config

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::sim {

inline constexpr const char* kLeaderName = "leader";

/// Whether a robot list ([laser] carriers, the [faults] robot lists) names
/// the robot `lname` (lower case): by its name (any case) or with 'all'.
bool namesRobot(const std::vector<std::string>& list, const std::string& lname);

struct ScenarioParams {
  std::string name = "reference";
  double duration_s = 30.0;
  std::int64_t seed = 1;
  std::string backend = "kinematic";
  std::string world;  ///< world .ini, relative to the scenario file
  /// The largest step at which the shipped scenarios keep their results
  /// (docs/benchmarks.md, "Physics step"; scripts/convergence.sh).
  double physics_dt_s = 0.002;
  double control_rate_hz = 100.0;
  std::vector<std::string> followers{"follower1"};
  /// Leaders beyond [leader], each a robot driven like it by a section of
  /// its own with [leader]'s keys; followers may follow them: several
  /// formations in one world.
  std::vector<std::string> extra_leaders;
  void visit(params::Visitor& v);
};

struct LeaderParams {
  Pose2 start{0.0, 0.0, 0.0};
  /// Its localization (empty: [localization] method).
  std::string localization;
  nav::TrajectoryParams trajectory;
  nav::ReactiveNavParams nav;  ///< driver = reactive_nav
  void visit(params::Visitor& v);
};

/// A leader of [scenario] extra_leaders: its section's name and keys.
struct ExtraLeader {
  std::string name;
  LeaderParams params;
  std::string nav_config_path;  ///< driver = reactive_nav: resolved
};

struct FollowerParams {
  std::string name;  ///< its section name
  std::string leader = kLeaderName;
  /// The second robot a two-leader law follows (empty: none).
  std::string leader2;
  Pose2 start{-1.5, 0.0, 0.0};
  formation::Slot slot;
  double separation2_m = 0.0;  ///< desired distance to leader2 [m]
  std::string controller = "lyapunov";
  std::string estimator = "svsf";
  /// The command filters after the law, in order.
  std::vector<std::string> filters{"saturation"};
  /// Where the follower's own pose for control comes from: estimate (its
  /// localization: [localization], or `localization` here) | odometry (its
  /// raw wheel odometry, whatever its localization) | ground_truth.
  std::string pose_source = "estimate";
  /// Its localization (empty: [localization] method).
  std::string localization;
  /// How an avoidance filter learns of the other robots: link (their
  /// broadcasts, through a link of its own to each, with [link]'s noise,
  /// delay and loss) | scan (only as points of its own scan).
  std::string neighbours = "link";
  void visit(params::Visitor& v);
};

/// The leader-state broadcast each follower receives from its leader
/// (formsim/sensors/link.h).
using LinkParams = sensors::LinkParams;

/// Formations that change shape: named shapes (a slot per follower) and a
/// schedule of switches.
struct FormationParams {
  /// Named shapes; each is a section of its own: [NAME] with one key per
  /// follower, `FOLLOWER = separation_m bearing_rad`.
  std::vector<std::string> shapes;
  /// Switches by time, "t_s:shape, t_s:shape" (t increasing); empty: the
  /// followers keep their own slots.
  std::string schedule;
  double transition_s = 5.0;  ///< slots move from old to new over this [s]
  /// Switching by event: below narrow_width_m of free width ahead (from
  /// the leader's scan) the formation takes narrow_shape; above
  /// wide_width_m it goes back (hysteresis). Empty: off.
  std::string narrow_shape;
  double narrow_width_m = 1.2;  ///< [m]
  double wide_width_m = 1.6;    ///< [m], > narrow_width_m
  double lookahead_m = 1.0;     ///< how far ahead the width is measured [m]
  /// Back to wide only once the leader has driven this far with the width
  /// above wide_width_m [m] (the followers behind it have left the
  /// passage); < 0: the narrow shape's longest separation.
  double wide_after_m = -1.0;
  /// On a switch: keep (each follower takes its own slot of the new shape)
  /// | optimal (the followers of one leader share out the new slots for
  /// the least total travel of their slot points).
  std::string assignment = "keep";
  /// Shapes whose separations are distances along the leader's travelled
  /// path (Slot::along_path; the bearings unused): a column that follows
  /// the leader through doors.
  std::vector<std::string> path_shapes;
  void visit(params::Visitor& v);
};

/// One named shape: the slot (separation, bearing) of the followers it
/// names, indexed like Scenario::followers (unset: keeps its slot).
struct Shape {
  std::string name;
  bool along_path = false;  ///< listed in [formation] path_shapes
  std::vector<std::optional<formation::Slot>> slots;
};

struct ShapeSwitch {
  double t_s = 0.0;
  std::size_t shape = 0;  ///< index into Scenario::shapes
};

struct MetricsParams {
  double settle_threshold_m = 0.05;
  double clearance_rate_hz = 10.0;
  /// "Stuck" on ground truth: error above stuck_error_m for longer than
  /// stuck_after_s (whatever held the follower back).
  double stuck_error_m = 1.0;
  double stuck_after_s = 10.0;
  /// Waypoints reached by ground truth: within nav_tolerance_m + this [m].
  double waypoint_margin_m = 0.05;
  void visit(params::Visitor& v);
};

struct Scenario {
  std::string source;      ///< the config path it came from
  std::string world_path;  ///< scenario.world resolved against source
  /// The world at world_path, loaded (and checked against the start poses
  /// and waypoints) by loadScenario(); null without a world, or when a
  /// caller set world_path itself (the simulation then loads it).
  std::shared_ptr<const world::OccupancyWorld> world;
  /// Followers the config's file lists in [scenario] followers but a --set
  /// override dropped: their sections were validated, they do not run.
  std::vector<std::string> dropped_followers;
  /// The reactive navigator's MRPT config (driver = reactive_nav): leader
  /// nav_config resolved against source, or the shipped one.
  std::string nav_config_path;
  ScenarioParams scenario;
  LeaderParams leader;
  std::vector<FollowerParams> followers;
  /// [scenario] extra_leaders, in that order.
  std::vector<ExtraLeader> extra_leaders;
  /// Parameters of every registered controller, filter and estimator.
  formation::ParamBook components;
  LinkParams link;
  FaultParams faults;
  FormationParams formation;
  std::vector<Shape> shapes;
  std::vector<ShapeSwitch> schedule;  ///< in time order
  /// Index into shapes of [formation] narrow_shape, if set.
  std::optional<std::size_t> narrow_shape;
  MetricsParams metrics;
  ClutterParams clutter;  ///< random boxes added to the world
  physics::BurgerParams burger;
  physics::OdeParams ode;  ///< step_s is taken from scenario.physics_dt_s
  sensors::OdometryParams odometry;
  sensors::GyroParams imu;
  sensors::LaserParams laser;
  localization::LocalizationParams localization;
};

/// The robots of a scenario, indexed as in the simulation: the leader,
/// the followers in [scenario] followers order, then the extra leaders.
std::size_t robotCount(const Scenario& sc);
/// Robot r's name as configured (its section's name; "leader" for 0).
std::string robotName(const Scenario& sc, std::size_t r);
/// Robot r's start pose.
const Pose2& robotStart(const Scenario& sc, std::size_t r);
/// Robot r's driver section, if it is a leader (0 or an extra leader).
const LeaderParams* leaderParams(const Scenario& sc, std::size_t r);
/// Robot r as an extra leader, or null (the leader or a follower).
const ExtraLeader* extraLeader(const Scenario& sc, std::size_t r);
/// The resolved navigator config of leader robot r (driver = reactive_nav).
const std::string& navConfigPath(const Scenario& sc, std::size_t r);
/// fn(section, params) for [leader], then for each extra leader in order.
template <class Fn>
void forEachLeader(const Scenario& sc, Fn&& fn) {
  fn(std::string(kLeaderName), sc.leader);
  for (const ExtraLeader& e : sc.extra_leaders) fn(e.name, e.params);
}

/// Robot r's localization, resolved: its section's `localization` or
/// [localization] method; auto is pf for a robot carrying a laser in a
/// world with walls (`world`, may be null), odometry otherwise.
localization::Method localizationOf(const Scenario& sc, std::size_t r,
                                    const world::OccupancyWorld* world);

/// Robot names (follower sections): 1-32 characters, a letter then
/// letters, digits, '_' or '-'. They reach file names, CSV fields and plot
/// scripts, so nothing else is accepted.
bool isValidRobotName(const std::string& name);
/// Scenario names: at most 256 bytes of valid UTF-8, no control characters
/// (they reach summary.json, CSV files and consoles; never a script).
bool isValidScenarioName(const std::string& name);
extern const char* const kRobotNameRule;
extern const char* const kScenarioNameRule;
/// The most robots a run takes from a config (the leader, its followers
/// and the extra leaders): bench_swarm's largest swarm, built in code, is
/// 10 000.
inline constexpr std::size_t kMaxRobots = 10000;

/// Sections the scenario loader understands (follower sections aside): the
/// fixed ones and every registered component's, in reference.ini order.
std::vector<std::string> scenarioSections();

/// Loads and validates a scenario from `doc` (cross-checks included:
/// followers exist, leaders resolve without cycles, rates are compatible).
/// `other_sections` are the sections other parts of the program read
/// (e.g. [output]): no robot may be named like them either.
/// Does not check for unknown keys: the caller does, once every part of the
/// program has taken its sections.
/// `dropped_followers` are followers of the file's own [scenario]
/// followers that an override left out (see loadRunConfig): their sections
/// are loaded and checked but not run; [laser] carriers, [faults] robot
/// lists and formation shapes that name them ignore them, and a running
/// follower whose leader or leader2 is one of them is an error.
Scenario loadScenario(config::IniDocument& doc,
                      const std::vector<std::string>& other_sections = {},
                      const std::vector<std::string>& dropped_followers = {});

/// Writes every scenario section with its defaults (for reference.ini).
void writeScenarioReference(config::IniWriter& w);

}  // namespace formsim::sim
