#include "formsim/sim/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "broadcast.h"
#include "follower_agent.h"
#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/rng.h"
#include "formsim/formation/assignment.h"
#include "formsim/formation/cbf.h"
#include "formsim/formation/trail.h"
#include "formsim/nav/reactive_leader.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/physics/kinematic.h"
#include "formsim/physics/ode_backend.h"
#include "formsim/physics/true_wheels.h"
#include "formsim/sim/clutter.h"
#include "formsim/sim/faults.h"
#include "formsim/sim/state_check.h"
#include "formsim/world/world.h"
#include "localization_stage.h"
#include "metrics.h"
#include "sensing.h"

namespace formsim::sim {

using detail::FollowerAgent;

struct Simulation::Impl {
  Scenario sc;
  // The plant.
  std::unique_ptr<physics::Backend> backend;
  FaultyBackend* faulty = nullptr;  ///< backend, if any fault is configured
  std::unique_ptr<world::OccupancyWorld> world;
  physics::GroundTruth truth;  ///< every robot, read once per tick
  double t_s = 0.0;            ///< the sim clock the robot adapters read
  // Sensing and communication.
  detail::OdometrySensors odometry;
  std::unique_ptr<detail::Lasers> lasers;
  std::unique_ptr<detail::Localizers> localizers;
  std::unique_ptr<detail::Broadcasts> broadcasts;
  // The robots' minds: the leaders' drivers ([leader] first, then the
  // extra leaders) and the followers, leaders before their followers.
  struct Head {
    std::size_t robot = 0;
    const LeaderParams* params = nullptr;
    std::unique_ptr<nav::SimulatedRobot> adapter;  ///< reactive_nav only
    std::unique_ptr<nav::ReactiveLeader> nav;      ///< reactive_nav only
    int carrier = -1;                              ///< its laser
    double path_m = 0.0;                           ///< driven (truth)
    std::vector<double> closest;  ///< reactive_nav: per waypoint (truth)
    Pose2 prev;
    std::optional<double> finished_at_s;
  };
  std::vector<Head> heads;
  std::vector<FollowerAgent> followers;
  std::vector<std::size_t> order;
  bool perceiving = false;  ///< some follower runs an avoidance filter
  // Formation shapes: per follower the slot moving from `from` to `to`
  // since `t_switch`; the next switch of the schedule.
  std::vector<formation::Slot> slot_from, slot_to, slot_now;
  double t_switch = 0.0;
  std::size_t next_switch = 0;
  std::string shape_now;
  std::vector<ShapeEvent> shape_events;
  static constexpr std::size_t kOwnSlots = static_cast<std::size_t>(-1);
  std::size_t scheduled = kOwnSlots, current = kOwnSlots;  ///< shape index
  bool narrow = false;         ///< in a narrow passage ([formation] narrow_*)
  bool slots_settled = false;  ///< the last transition is over and applied
  double free_width = 0.0;     ///< the last width measured [m]
  std::vector<Point2> leader_scan_B;  ///< scratch
  void updateShapes(double t, double tolerance_s);
  void measureFreeWidth(double leader_path_m);
  std::optional<double> wide_since_m;  ///< leader path when width went wide
  double wide_after_m = 0.0;           ///< [formation] wide_after_m resolved
  void assignSlots(std::size_t shape);
  // Slots along the path: each leader's true path, for the metrics.
  std::map<std::size_t, formation::PathTrail> truth_trails;
  void updatePathTargets();
  // Deadlocks the followers' avoidance filters declared.
  std::vector<DeadlockEvent> deadlock_events;
  void watchDeadlocks(std::size_t follower, double t, double error_m);
  // Metrics and observers.
  std::unique_ptr<detail::Clearance> clearance;
  std::vector<std::size_t> follower_robots;  ///< per follower
  std::vector<double> min_wall, min_robot;   ///< per follower
  std::vector<Observer*> observers;
  std::function<void(double, double)> progress;
  const volatile std::sig_atomic_t* stop = nullptr;
};

namespace {
/// Slot a + s (b - a), bearings along the shorter way round.
formation::Slot blend(const formation::Slot& a, const formation::Slot& b,
                      double s) {
  formation::Slot o = b;
  o.separation_m = a.separation_m + s * (b.separation_m - a.separation_m);
  o.bearing_rad = a.bearing_rad + s * wrapToPi(b.bearing_rad - a.bearing_rad);
  // Along the path only once there: the blend is between rigid slots.
  o.along_path = b.along_path && s >= 1.0;
  return o;
}
}  // namespace

/// Records the leaders' true paths and moves the metrics' target of every
/// follower on a slot along the path to its point on that path.
void Simulation::Impl::updatePathTargets() {
  for (auto& [robot, trail] : truth_trails)
    trail.add({truth.pose[robot].x, truth.pose[robot].y});
  for (std::size_t i = 0; i < followers.size(); ++i) {
    FollowerAgent& a = followers[i];
    if (!slot_now[i].along_path) continue;
    const Pose2& L = truth.pose[a.target.leader];
    Point2 p;
    if (!truth_trails[a.target.leader].pointBehind({L.x, L.y},
                                                   slot_now[i].separation_m, p))
      continue;  // the rigid point, as the follower does
    const double dx = p.x - L.x, dy = p.y - L.y;
    const double c = truth.cos_th[a.target.leader],
                 sn = truth.sin_th[a.target.leader];
    a.target.p_L = {c * dx + sn * dy, -sn * dx + c * dy};
  }
}

/// Opens a DeadlockEvent when one of the follower's filters declares it
/// stuck, and closes it when the filter lets it go.
void Simulation::Impl::watchDeadlocks(std::size_t i, double t, double error_m) {
  FollowerAgent& a = followers[i];
  for (FollowerAgent::Deadlock& d : a.deadlocks) {
    const formation::StuckDetector& det = *d.filter->deadlock();
    const bool open = d.open != FollowerAgent::Deadlock::kNone;
    if (det.stuck() && !open) {
      DeadlockEvent ev;
      ev.t_s = t;
      ev.blocked_since_s = std::max(0.0, t - det.blockedFor());
      ev.follower = sc.followers[i].name;
      ev.filter = d.filter->name();
      ev.pose = truth.pose[a.target.robot];
      ev.error_m = error_m;
      d.open = deadlock_events.size();
      d.blocked_time_s = det.stuckTime();
      deadlock_events.push_back(ev);
    } else if (!det.stuck() && open) {
      deadlock_events[d.open].duration_s = det.stuckTime() - d.blocked_time_s;
      d.open = FollowerAgent::Deadlock::kNone;
    }
  }
}

void Simulation::Impl::updateShapes(double t, double tolerance_s) {
  std::string reason = "schedule";
  while (next_switch < sc.schedule.size() &&
         sc.schedule[next_switch].t_s <= t + tolerance_s)
    scheduled = sc.schedule[next_switch++].shape;
  std::size_t wanted = scheduled;
  if (sc.narrow_shape && narrow) wanted = *sc.narrow_shape;
  if (wanted != current) {
    if (sc.narrow_shape &&
        (wanted == *sc.narrow_shape) != (current == *sc.narrow_shape))
      reason = narrow ? "narrow" : "wide";
    for (std::size_t i = 0; i < followers.size(); ++i) {
      slot_from[i] = slot_now[i];
      if (slot_from[i].along_path) {
        // Leaving a path shape: from where the slot point is now.
        const Point2 p = followers[i].component->lastInput().p_L;
        slot_from[i].separation_m = std::hypot(p.x, p.y);
        slot_from[i].bearing_rad = std::atan2(p.y, p.x);
        slot_from[i].along_path = false;
      }
      slot_to[i] = sc.followers[i].slot;
      if (wanted != kOwnSlots && sc.shapes[wanted].slots[i])
        slot_to[i] = *sc.shapes[wanted].slots[i];
    }
    if (sc.formation.assignment == "optimal") assignSlots(wanted);
    t_switch = t;
    const std::string to = wanted == kOwnSlots ? "" : sc.shapes[wanted].name;
    shape_events.push_back(
        {t, reason, shape_now, to, reason == "schedule" ? 0.0 : free_width});
    shape_now = to;
    current = wanted;
    slots_settled = false;
  }
  if (slots_settled) return;  // nothing moves until the next switch
  // Smoothstep from the old slots to the new over transition_s.
  const double u =
      std::clamp((t - t_switch) / sc.formation.transition_s, 0.0, 1.0);
  const double s = u * u * (3.0 - 2.0 * u);
  for (std::size_t i = 0; i < followers.size(); ++i) {
    const formation::Slot slot = blend(slot_from[i], slot_to[i], s);
    slot_now[i] = slot;
    FollowerAgent& a = followers[i];
    a.component->setSlot(slot);
    a.target.p_L = slot.p_L();
    a.target.separation_m = slot.separation_m;
  }
  slots_settled = u >= 1.0;
}

/// Shares the new slots out among the followers of each leader (those the
/// shape names, or all for the own slots) for the least total distance
/// from where their control points are (ground truth) to their new slot
/// points, in the leader's frame; each keeps its own offset d.
void Simulation::Impl::assignSlots(std::size_t shape) {
  std::map<std::size_t, std::vector<std::size_t>> by_leader;
  for (std::size_t i = 0; i < followers.size(); ++i)
    if (shape == kOwnSlots || sc.shapes[shape].slots[i])
      by_leader[followers[i].target.leader].push_back(i);
  for (const auto& [leader, group] : by_leader) {
    const std::size_t n = group.size();
    if (n < 2) continue;
    // Where each follower's control point is now (ground truth), in its
    // leader's frame: the travel is from there, not from the old slot
    // (after a column the old slots tie, and followers that passed each
    // other would be sent across each other's paths).
    const Pose2& L = truth.pose[leader];
    const double cl = std::cos(L.theta), sl = std::sin(L.theta);
    std::vector<Point2> at(n);
    for (std::size_t a = 0; a < n; ++a) {
      const FollowerAgent& f = followers[group[a]];
      const Point2 o = formation::offsetPoint_W(truth.pose[f.target.robot],
                                                f.target.offset_m);
      const double dx = o.x - L.x, dy = o.y - L.y;
      at[a] = {cl * dx + sl * dy, -sl * dx + cl * dy};
    }
    std::vector<std::vector<double>> cost(n, std::vector<double>(n));
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = 0; b < n; ++b) {
        const Point2 q = slot_to[group[b]].p_L();
        cost[a][b] = std::hypot(at[a].x - q.x, at[a].y - q.y);
      }
    const auto job = formation::minCostAssignment(cost);
    std::vector<formation::Slot> to(n);
    for (std::size_t a = 0; a < n; ++a) {
      to[a] = slot_to[group[job[a]]];
      to[a].offset_m = slot_to[group[a]].offset_m;
    }
    for (std::size_t a = 0; a < n; ++a) slot_to[group[a]] = to[a];
  }
}

/// The free width ahead of the leader from its newest scan: the nearest
/// hit on each side within lookahead_m ahead of its axle, added (a side
/// with no hit counts the laser's range). Enters / leaves the narrow state
/// with hysteresis.
void Simulation::Impl::measureFreeWidth(double leader_path_m) {
  const int c = lasers->carrierOf(0);
  if (c < 0) return;
  sensors::scanPointsB(lasers->last(static_cast<std::size_t>(c)),
                       lasers->params(), leader_scan_B);
  double left = sc.laser.range_max_m, right = sc.laser.range_max_m;
  for (const Point2& q : leader_scan_B) {
    if (q.x < 0.0 || q.x > sc.formation.lookahead_m) continue;
    if (q.y >= 0.0)
      left = std::min(left, q.y);
    else
      right = std::min(right, -q.y);
  }
  free_width = left + right;
  if (!narrow) {
    narrow = free_width < sc.formation.narrow_width_m;
    wide_since_m.reset();
  } else if (free_width > sc.formation.wide_width_m) {
    // Wide ahead; wide again once the leader has driven wide_after_m so.
    if (!wide_since_m) wide_since_m = leader_path_m;
    if (leader_path_m - *wide_since_m >= wide_after_m) narrow = false;
  } else {
    wide_since_m.reset();
  }
}

namespace {
/// Lower-case name of robot r.
std::string lowerName(const Scenario& sc, std::size_t r) {
  return config::lower(robotName(sc, r));
}
}  // namespace

Simulation::Simulation(const Scenario& sc) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.sc = sc;
  using config::lower;
  if (sc.scenario.backend == "ode")
    m.backend = std::make_unique<physics::OdeBackend>(sc.burger, sc.ode);
  else
    m.backend = std::make_unique<physics::KinematicBackend>(sc.burger);
  if (!sc.world_path.empty()) {
    // loadScenario() loaded (and checked) it already.
    m.world = std::make_unique<world::OccupancyWorld>(
        sc.world ? *sc.world : world::OccupancyWorld::load(sc.world_path));
    if (sc.clutter.boxes > 0) {
      std::vector<Point2> keep;
      for (std::size_t r = 0; r < robotCount(sc); ++r) {
        const Pose2& p = robotStart(sc, r);
        keep.push_back({p.x, p.y});
      }
      for (std::size_t r = 0; r < robotCount(sc); ++r)
        if (const LeaderParams* lp = leaderParams(sc, r)) {
          const auto& wp = lp->nav.waypoints_m;
          for (std::size_t i = 0; i + 1 < wp.size(); i += 2)
            keep.push_back({wp[i], wp[i + 1]});
        }
      m.world = std::make_unique<world::OccupancyWorld>(withClutter(
          *m.world,
          generateClutter(sc.clutter,
                          static_cast<std::uint64_t>(sc.scenario.seed), keep)));
    }
    for (const world::Box& b : m.world->wallBoxes())
      m.backend->addStaticBox(b.x_min, b.y_min, b.x_max, b.y_max,
                              m.world->wallHeight());
  }
  const auto seed = static_cast<std::uint64_t>(sc.scenario.seed);
  const double control_dt = 1.0 / sc.scenario.control_rate_hz;
  const double tolerance = 1e-9 * control_dt;

  // Robots and their odometry. A robot with a wheel-model mismatch
  // integrates its odometry with the wrong wheels too.
  const std::size_t n_robots = robotCount(sc);
  const auto odometryOf = [&sc](const std::string& lname) {
    sensors::OdometryParams p = sc.odometry;
    if (sc.faults.mismatch() && namesRobot(sc.faults.mismatch_robots, lname)) {
      p.wheel_radius_m *= 1.0 + sc.faults.wheel_radius_error;
      p.wheel_separation_m *= 1.0 + sc.faults.wheel_separation_error;
    }
    return p;
  };
  std::map<std::string, std::size_t> robot_of;  // lower-cased name -> index
  m.odometry.odometry.reserve(n_robots);
  std::vector<physics::WheelErrors> wheels(n_robots);
  bool any_wheel_error = false;
  const bool exact_gyro = sc.odometry.noise_model == "none";
  for (std::size_t r = 0; r < n_robots; ++r) {
    const Pose2& start = robotStart(sc, r);
    m.backend->addRobot(start);
    const std::string name = lowerName(sc, r);
    robot_of[name] = r;
    m.odometry.odometry.emplace_back(odometryOf(name), start,
                                     Rng::stream(seed, "odometry/" + name));
    m.odometry.gyros.emplace_back(sc.imu, start.theta, exact_gyro,
                                  Rng::stream(seed, "imu/" + name));
    Rng wheel_rng = Rng::stream(seed, "wheels/" + name);
    wheels[r] = sensors::drawWheelErrors(sc.odometry, wheel_rng);
    any_wheel_error = any_wheel_error || wheels[r].any();
  }
  // The robots' true wheels (the burger odometry's systematic errors live
  // in the plant: the encoders count what these wheels turn).
  if (any_wheel_error)
    m.backend = std::make_unique<physics::TrueWheelsBackend>(
        std::move(m.backend), std::move(wheels), sc.burger.wheel_separation_m);
  m.odometry.needed.assign(n_robots, 0);
  m.odometry.poses.resize(n_robots);
  m.odometry.gyro_rate.assign(n_robots, 0.0);
  m.odometry.gyro_yaw.assign(n_robots, 0.0);
  m.odometry.prev_theta.assign(n_robots, 0.0);
  m.localizers =
      std::make_unique<detail::Localizers>(sc, m.world.get(), seed, control_dt);
  detail::Localizers& loc = *m.localizers;

  // Who broadcasts what.
  m.broadcasts = std::make_unique<detail::Broadcasts>(
      n_robots, sc.link.rate_hz, sc.link.state_source != "ground_truth",
      tolerance);
  const bool broadcast_estimate = sc.link.state_source == "estimate";
  // Robot r's own pose is used: its estimate, or its raw odometry.
  const auto uses = [&m, &loc](std::size_t r, PoseSource source) {
    if (source == PoseSource::ground_truth) return;
    m.odometry.needed[r] = 1;
    if (source == PoseSource::estimate) loc.track(r);
  };
  const PoseSource broadcast_source =
      broadcast_estimate ? PoseSource::estimate : PoseSource::odometry;

  // Faults: the plant behind a wrapper, only if one is configured (the
  // common case keeps the direct calls).
  if (sc.faults.slip() &&
      !m.backend->setWheelFriction(0, sc.burger.wheel_friction))
    throw InputError(sc.source, "faults", "slip_robots", "",
                     "no slip on the " + sc.scenario.backend +
                         " backend (wheel slip needs backend = ode)");
  if (sc.faults.any()) {
    std::vector<RobotFaults> rf(n_robots);
    for (std::size_t r = 0; r < n_robots; ++r) {
      const std::string name = lowerName(sc, r);
      rf[r].mismatch =
          sc.faults.mismatch() && namesRobot(sc.faults.mismatch_robots, name);
      rf[r].slip = sc.faults.slip() && namesRobot(sc.faults.slip_robots, name);
      rf[r].stall =
          sc.faults.stall() && namesRobot(sc.faults.stall_robots, name);
    }
    auto wrapped = std::make_unique<FaultyBackend>(std::move(m.backend),
                                                   sc.faults, std::move(rf),
                                                   sc.burger.wheel_friction);
    m.faulty = wrapped.get();
    m.backend = std::move(wrapped);
  }

  // Each follower: a FollowerComponent over its robot's CRobot2NavInterface
  // (after the fault wrapper: the adapters drive what the plant is), fed by
  // a link from each robot it follows.
  for (std::size_t i = 0; i < sc.followers.size(); ++i) {
    const FollowerParams& f = sc.followers[i];
    FollowerAgent a;
    detail::FollowerTarget& tg = a.target;
    tg.robot = robotOf(i).index;
    tg.leader = robot_of.at(lower(f.leader));
    tg.p_L = f.slot.p_L();
    tg.offset_m = f.slot.offset_m;
    tg.separation_m = f.slot.separation_m;
    const bool two = formation::controllers().find(f.controller)->leaders == 2;
    if (two) {
      tg.two_leaders = true;
      tg.leader2 = robot_of.at(lower(f.leader2));
      tg.separation2_m = f.separation2_m;
    }
    const std::string name = lower(f.name);
    // The noise keeps the stream it had before the link model; loss and
    // jitter draw from a stream of their own.
    a.link = std::make_unique<sensors::LeaderLink>(
        sc.link, Rng::stream(seed, "link/" + name),
        Rng::stream(seed, "link/" + name + "/channel"), tolerance);
    if (two)
      a.link2 = std::make_unique<sensors::LeaderLink>(
          sc.link, Rng::stream(seed, "link/" + name + "/2"),
          Rng::stream(seed, "link/" + name + "/2/channel"), tolerance);
    a.stats.threshold = sc.metrics.settle_threshold_m;
    a.stats.stuck_error = sc.metrics.stuck_error_m;
    a.stats.stuck_after = sc.metrics.stuck_after_s;
    a.stats.dt = 1.0 / sc.scenario.control_rate_hz;
    const PoseSource source = poseSourceFrom(f.pose_source);
    uses(tg.robot, source);
    m.broadcasts->add(tg.leader);
    if (two) m.broadcasts->add(tg.leader2);
    if (m.broadcasts->fromRobot()) {
      uses(tg.leader, broadcast_source);
      if (two) uses(tg.leader2, broadcast_source);
    }
    a.robot = std::make_unique<nav::SimulatedRobot>(
        *m.backend, tg.robot, &m.odometry.odometry[tg.robot], source, &m.t_s);
    a.robot->setGroundTruth(&m.truth);
    a.robot->setBelief(&loc.estimates()[tg.robot]);
    follower::FollowerConfig cfg;
    cfg.slot = f.slot;
    cfg.pose_source = source;
    cfg.second_separation_m = f.separation2_m;
    for (const Shape& sh : sc.shapes)
      if (sh.along_path && sh.slots[i]) cfg.record_path = true;
    follower::CommandFilters filters;
    for (const auto& name_f : f.filters)
      filters.push_back(
          formation::commandFilters().make(name_f, sc.components));
    a.component = std::make_unique<follower::FollowerComponent>(
        *a.robot, cfg, formation::estimators().make(f.estimator, sc.components),
        formation::controllers().make(f.controller, sc.components),
        std::move(filters),
        two ? formation::estimators().make(f.estimator, sc.components)
            : nullptr);
    for (const auto& filter : a.component->filters())
      if (filter->deadlock()) a.deadlocks.push_back({filter.get()});
    // Avoidance filters: their own laser and the other robots.
    for (const auto& name_f : f.filters)
      a.perceives =
          a.perceives || formation::commandFilters().find(name_f)->perceives;
    a.footprint_radius = sc.burger.footprintRadius();
    a.footprint_centre_x = sc.burger.chassis_x_m;
    a.component->setFootprint(a.footprint_radius, a.footprint_centre_x);
    if (a.perceives && f.neighbours == "link")
      for (std::size_t r = 0; r < n_robots; ++r) {
        if (r == tg.robot) continue;
        detail::NeighbourChannel ch;
        ch.robot = r;
        const std::string tag = "neighbour/" + name + "/" + lowerName(sc, r);
        ch.link = std::make_unique<sensors::LeaderLink>(
            sc.link, Rng::stream(seed, tag),
            Rng::stream(seed, tag + "/channel"), tolerance);
        a.neighbours.push_back(std::move(ch));
        m.broadcasts->add(r);
        if (m.broadcasts->fromRobot()) uses(r, broadcast_source);
      }
    if (cfg.record_path) m.truth_trails[tg.leader];
    m.follower_robots.push_back(tg.robot);
    m.followers.push_back(std::move(a));
  }
  if (sc.narrow_shape) {
    m.wide_after_m = sc.formation.wide_after_m;
    if (m.wide_after_m < 0.0) {
      m.wide_after_m = 0.0;
      for (const auto& slot : sc.shapes[*sc.narrow_shape].slots)
        if (slot) m.wide_after_m = std::max(m.wide_after_m, slot->separation_m);
    }
  }
  for (const auto& f : sc.followers) m.slot_now.push_back(f.slot);
  m.slot_from = m.slot_to = m.slot_now;
  m.min_wall.assign(m.followers.size(),
                    std::numeric_limits<double>::infinity());
  m.min_robot = m.min_wall;
  m.clearance = std::make_unique<detail::Clearance>(
      m.world.get(), sc.burger.chassis_x_m, sc.burger.footprintRadius());

  // Lasers.
  std::vector<std::size_t> carriers;
  std::vector<Rng> laser_rng;
  for (std::size_t r = 0; r < n_robots; ++r) {
    const std::string name = lowerName(sc, r);
    if (!namesRobot(sc.laser.carriers, name)) continue;
    carriers.push_back(r);
    laser_rng.push_back(Rng::stream(seed, "laser/" + name));
  }
  m.lasers = std::make_unique<detail::Lasers>(
      sc.laser, m.world.get(), std::move(carriers), std::move(laser_rng),
      sc.burger.length_m, sc.burger.width_m, sc.burger.chassis_x_m, tolerance);
  for (FollowerAgent& a : m.followers)
    if (a.perceives) {
      a.carrier = m.lasers->carrierOf(a.target.robot);
      m.perceiving = true;
    }

  // The leaders' drivers; a navigator is MRPT's reactive navigation on the
  // leader's odometry and laser (the loader checked that it carries one).
  for (std::size_t r = 0; r < n_robots; ++r) {
    const LeaderParams* lp = leaderParams(sc, r);
    if (!lp) continue;
    Impl::Head h;
    h.robot = r;
    h.params = lp;
    h.prev = robotStart(sc, r);
    if (lp->trajectory.driver == nav::kReactiveNavDriver) {
      uses(r, PoseSource::estimate);
      h.adapter = std::make_unique<nav::SimulatedRobot>(
          *m.backend, r, &m.odometry.odometry[r], PoseSource::estimate, &m.t_s);
      h.adapter->setGroundTruth(&m.truth);
      h.adapter->setBelief(&loc.estimates()[r]);
      h.closest.assign(lp->nav.waypoints_m.size() / 2,
                       std::numeric_limits<double>::infinity());
      h.carrier = m.lasers->carrierOf(r);
      nav::NavFootprint shape;
      shape.length_m = sc.burger.length_m;
      shape.width_m = sc.burger.width_m;
      shape.centre_x_m = sc.burger.chassis_x_m;
      h.nav = std::make_unique<nav::ReactiveLeader>(
          *h.adapter, lp->nav, navConfigPath(sc, r), shape);
      h.nav->setName(robotName(sc, r));
    }
    m.heads.push_back(std::move(h));
  }

  // Leaders before their followers: repeated passes over the config order
  // keep the order stable and deterministic (the loader rejected cycles).
  std::vector<bool> placed(n_robots, false);
  for (const Impl::Head& h : m.heads) placed[h.robot] = true;
  while (m.order.size() < m.followers.size()) {
    for (std::size_t i = 0; i < m.followers.size(); ++i) {
      const detail::FollowerTarget& t = m.followers[i].target;
      if (!placed[t.robot] && placed[t.leader] &&
          (!t.two_leaders || placed[t.leader2])) {
        placed[t.robot] = true;
        m.order.push_back(i);
      }
    }
  }
}

Simulation::~Simulation() = default;

void Simulation::addObserver(Observer* o) { impl_->observers.push_back(o); }

void Simulation::setProgress(std::function<void(double, double)> fn) {
  impl_->progress = std::move(fn);
}

void Simulation::setStopFlag(const volatile std::sig_atomic_t* flag) {
  impl_->stop = flag;
}

const world::OccupancyWorld* Simulation::world() const {
  return impl_->world.get();
}

std::vector<std::string> Simulation::robotNames() const {
  std::vector<std::string> names;
  for (std::size_t r = 0; r < robotCount(impl_->sc); ++r)
    names.push_back(robotName(impl_->sc, r));
  return names;
}

Result Simulation::run() {
  Impl& m = *impl_;
  const Scenario& sc = m.sc;
  physics::Backend& backend = *m.backend;
  const double control_dt = 1.0 / sc.scenario.control_rate_hz;
  const auto n_ticks = static_cast<std::size_t>(
      std::llround(sc.scenario.duration_s * sc.scenario.control_rate_hz));
  const auto clearance_every = static_cast<std::size_t>(
      std::max<long long>(1, std::llround(sc.scenario.control_rate_hz /
                                          sc.metrics.clearance_rate_hz)));
  const bool observed = !m.observers.empty();
  detail::Localizers& loc = *m.localizers;
  if (observed) {
    m.odometry.needed.assign(m.odometry.needed.size(), 1);
    for (std::size_t r = 0; r < m.odometry.needed.size(); ++r) loc.track(r);
  }
  const bool any_odometry = m.odometry.any();
  bool navigating = false;
  for (const Impl::Head& h : m.heads) navigating = navigating || h.nav;
  // Scans are taken only when something reads them.
  const bool need_scans =
      !m.lasers->empty() && (observed || navigating || m.perceiving ||
                             sc.narrow_shape || loc.filtering());
  // Each follower's own pose, as its law sees it: its estimate, its raw
  // odometry or ground truth.
  const auto ownPose = [&m](const FollowerAgent& a) -> const Pose2& {
    const std::size_t r = a.target.robot;
    switch (a.component->config().pose_source) {
      case PoseSource::estimate:
        return m.localizers->estimates()[r];
      case PoseSource::odometry:
        return m.odometry.poses[r];
      case PoseSource::ground_truth:
        break;
    }
    return m.truth.pose[r];
  };
  const std::vector<Pose2>& broadcast_poses =
      sc.link.state_source == "estimate" ? loc.estimates() : m.odometry.poses;
  std::vector<sensors::LaserScan> scans;
  std::vector<FollowerSample> samples(m.followers.size());
  physics::GroundTruth& gt = m.truth;
  std::size_t next_progress = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  std::size_t ticks_done = n_ticks + 1;
  std::string stopped;

  for (std::size_t k = 0; k <= n_ticks; ++k) {
    // k / rate (not k * dt) so that tick times print as the decimals they
    // are (37.41, not 37.410000000000004).
    const double t = static_cast<double>(k) / sc.scenario.control_rate_hz;
    m.t_s = t;
    // Fault windows switch at the tick, before any command.
    if (m.faulty) m.faulty->setTime(t);
    gt.capture(backend);
    if (const auto bad = firstNonFinite(gt)) {
      ticks_done = k;
      stopped = "non-finite state of robot " + robotNames()[*bad] +
                " at t = " + config::formatReal(t) + " s";
      break;
    }
    // Sensors first: odometry integrates the wheel rotation since t_k-1;
    // the scans due; then every robot's localization.
    if (any_odometry) m.odometry.update(k, backend, control_dt, gt);
    scans.clear();
    const bool scanned =
        need_scans && m.lasers->scanIfDue(t, gt.pose, observed, scans);
    loc.update(t, m.odometry.poses, *m.lasers, scanned, gt);
    for (Impl::Head& h : m.heads)
      for (std::size_t w = 0; w < h.closest.size(); ++w) {
        const auto& wp = h.params->nav.waypoints_m;
        const Pose2& p = gt.pose[h.robot];
        h.closest[w] = std::min(
            h.closest[w], std::hypot(p.x - wp[2 * w], p.y - wp[2 * w + 1]));
      }
    m.broadcasts->tick(t, m.odometry.odometry, broadcast_poses);
    if (scanned) {
      for (const Impl::Head& h : m.heads)
        if (h.nav && h.carrier >= 0)
          h.adapter->setScan(
              &m.lasers->last(static_cast<std::size_t>(h.carrier)),
              &m.lasers->params());
      if (sc.narrow_shape) m.measureFreeWidth(m.heads[0].path_m);
      // Each avoiding follower's own scan, with the pose it believes it
      // had when it was taken.
      for (FollowerAgent& a : m.followers) {
        if (a.carrier < 0) continue;
        sensors::scanPointsB(
            m.lasers->last(static_cast<std::size_t>(a.carrier)),
            m.lasers->params(), a.scan_B);
        a.component->setScan(a.scan_B, ownPose(a));
      }
    }

    if (!sc.schedule.empty() || sc.narrow_shape)
      m.updateShapes(t, 1e-9 * control_dt);
    if (!m.truth_trails.empty()) m.updatePathTargets();

    // The leaders' drivers; their twists as commanded for [t_k, t_k+1).
    for (Impl::Head& h : m.heads) {
      if (h.nav) {
        h.nav->tick(t);
        if (!h.finished_at_s && h.nav->finished() && !h.nav->failed())
          h.finished_at_s = t;
      } else {
        backend.setCommand(h.robot,
                           nav::trajectoryTwist(h.params->trajectory, t));
      }
      const std::size_t r = h.robot;
      gt.twist[r] = backend.twist(r);
      h.path_m += std::hypot(gt.pose[r].x - h.prev.x, gt.pose[r].y - h.prev.y);
      h.prev = gt.pose[r];
    }

    for (std::size_t oi : m.order) {
      FollowerAgent& a = m.followers[oi];
      const follower::FollowerStep st = a.tick(t, *m.broadcasts, gt);
      gt.twist[a.target.robot] = backend.twist(a.target.robot);
      const detail::TrueError e = detail::trueError(a.target, gt);
      a.stats.add(t, e.norm, e.theta_e);
      if (!a.deadlocks.empty()) m.watchDeadlocks(oi, t, e.norm);
      if (observed) {
        FollowerSample& s = samples[oi];
        s.follower = oi;
        s.robot = {a.target.robot};
        s.leader = {a.target.leader};
        s.x_e_m = e.x_e;
        s.y_e_m = e.y_e;
        s.error_m = e.norm;
        s.theta_e_rad = e.theta_e;
        const auto sm =
            formation::measureSlot(gt.pose[a.target.leader],
                                   gt.pose[a.target.robot], a.target.offset_m);
        s.separation_m = sm.separation_m;
        s.bearing_rad = sm.bearing_rad;
        s.command = st.command;
        s.estimate_valid = st.estimate_valid;
        s.estimate = a.component->estimator().state();
        const Pose2& L = gt.pose[a.target.leader];
        const double cl = gt.cos_th[a.target.leader],
                     sl = gt.sin_th[a.target.leader];
        s.slot_W = {L.x + cl * a.target.p_L.x - sl * a.target.p_L.y,
                    L.y + sl * a.target.p_L.x + cl * a.target.p_L.y};
        for (const auto& msg : a.inbox)
          if (!(msg.stamp_s <= s.link_stamp_s)) s.link_stamp_s = msg.stamp_s;
        const sensors::LinkStats& ls = a.link->stats();
        s.link_sent = ls.sent;
        s.link_lost = ls.lost_blackout + ls.lost_burst + ls.lost_drop;
      }
    }

    if (k % clearance_every == 0)
      m.clearance->update(gt, m.follower_robots, m.min_wall, m.min_robot);

    if (observed) {
      TickView view{t, &gt.pose, &gt.twist, &m.odometry.poses, &samples};
      view.scans = &scans;
      view.odometry_state = &m.odometry.odometry;
      view.estimates = &loc.estimates();
      view.gyro_rate = &m.odometry.gyro_rate;
      view.gyro_yaw = &m.odometry.gyro_yaw;
      for (Observer* o : m.observers) o->onTick(view);
    }
    if (m.progress && k >= next_progress) {
      m.progress(t, sc.scenario.duration_s);
      next_progress = k + std::max<std::size_t>(1, n_ticks / 100);
    }
    if (m.stop && *m.stop && k < n_ticks) {
      ticks_done = k + 1;
      stopped = "interrupted";
      break;
    }
    if (k < n_ticks) backend.advance(control_dt);
  }

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0)
          .count();
  Result r;
  r.ticks = ticks_done;
  r.sim_time_s = static_cast<double>(ticks_done > 0 ? ticks_done - 1 : 0) /
                 sc.scenario.control_rate_hz;
  r.interrupted = stopped == "interrupted";
  r.stopped = stopped;
  r.wall_time_s = wall;
  r.real_time_factor = wall > 0.0 ? r.sim_time_s / wall
                                  : std::numeric_limits<double>::infinity();
  r.collisions = backend.collisions();
  r.collisions_modelled = backend.modelsContacts();
  r.max_penetration_m = backend.maxPenetration();
  r.solver_share = backend.solverShare();
  r.collision_log = backend.collisionLog();
  r.shape_events = m.shape_events;
  r.localization = loc.results();
  r.localization_events = loc.events();
  r.deadlocks = m.deadlock_events;
  const auto involved = [&r](std::size_t robot) {
    std::size_t n = 0;
    for (const auto& c : r.collision_log)
      n += c.robot == robot || c.other == static_cast<long>(robot);
    return n;
  };
  for (Impl::Head& h : m.heads) {
    LeaderResult lr;
    lr.name = robotName(sc, h.robot);
    lr.collisions = involved(h.robot);
    lr.driver = h.params->trajectory.driver;
    lr.path_length_m = h.path_m;
    if (h.nav) {
      h.nav->flushEvents();
      lr.waypoints_total = h.nav->waypointsTotal();
      lr.waypoints_reached = h.nav->waypointsReached();
      lr.waypoint_closest_m = h.closest;
      lr.waypoint_truth_tolerance_m =
          h.params->nav.tolerance_m + sc.metrics.waypoint_margin_m;
      for (double d : h.closest)
        lr.waypoints_reached_truth += d <= lr.waypoint_truth_tolerance_m;
      lr.navigation_finished = h.nav->finished();
      lr.navigation_failed = h.nav->failed();
      lr.navigation_failure = h.nav->failure();
      lr.waypoints_skipped = h.nav->waypointsSkipped();
      lr.navigation_finished_at_s = h.finished_at_s;
      lr.events = h.nav->events();
    }
    if (h.robot == 0)
      r.leader = std::move(lr);
    else
      r.extra_leaders.push_back(std::move(lr));
  }
  for (std::size_t i = 0; i < m.followers.size(); ++i) {
    const FollowerParams& fp = sc.followers[i];
    FollowerResult fr;
    fr.name = fp.name;
    fr.leader = fp.leader;
    fr.controller = fp.controller;
    fr.estimator = fp.estimator;
    m.followers[i].stats.fill(fr, r.sim_time_s);
    fr.min_wall_clearance_m = m.min_wall[i];
    fr.min_robot_clearance_m = m.min_robot[i];
    fr.min_clearance_m =
        std::min(fr.min_wall_clearance_m, fr.min_robot_clearance_m);
    fr.collisions = involved(robotOf(i).index);
    for (const DeadlockEvent& d : m.deadlock_events)
      fr.deadlocks += d.follower == fp.name;
    for (const auto& d : m.followers[i].deadlocks)
      fr.deadlock_time_s += d.filter->deadlock()->stuckTime();
    r.followers.push_back(fr);
  }
  return r;
}

}  // namespace formsim::sim
