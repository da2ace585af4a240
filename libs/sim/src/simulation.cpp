#include "formsim/sim/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/rng.h"
#include "formsim/core/schedule.h"
#include "formsim/core/sort.h"
#include "formsim/follower/follower_component.h"
#include "formsim/nav/reactive_leader.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/physics/kinematic.h"
#include "formsim/physics/ode_backend.h"
#include "formsim/sensors/link.h"
#include "formsim/sensors/odometry.h"
#include "formsim/sim/faults.h"
#include "formsim/world/world.h"

namespace formsim::sim {

namespace {

/// Online error statistics of one follower, O(1) memory so that 10 000
/// followers over a long run stay cheap.
struct ErrorStats {
  double threshold = 0.0;
  double sum_sq = 0.0;
  std::size_t n = 0;
  double max = 0.0, last = 0.0;
  // Sum and count at the last sample at or above the threshold; the steady
  // RMS is over the samples after it, i.e. from the settle time on.
  double sum_sq_at_last_above = 0.0;
  std::size_t n_at_last_above = 0;
  std::optional<double> settled_since;

  void add(double t, double e) {
    sum_sq += e * e;
    ++n;
    max = std::max(max, e);
    last = e;
    if (!(e < threshold)) {  // NaN counts as not settled
      sum_sq_at_last_above = sum_sq;
      n_at_last_above = n;
      settled_since.reset();
    } else if (!settled_since) {
      settled_since = t;
    }
  }
};

/// A follower: formsim drives it exactly as it would drive a robot outside
/// the simulator, a FollowerComponent over the robot's CRobot2NavInterface.
struct Follower {
  std::size_t robot = 0;         ///< backend index
  std::size_t leader_robot = 0;  ///< backend index of its leader
  std::unique_ptr<nav::SimulatedRobot> iface;
  std::unique_ptr<follower::FollowerComponent> component;
  std::unique_ptr<sensors::LeaderLink> link;  ///< from its leader
  ErrorStats stats;
  double min_clearance = std::numeric_limits<double>::infinity();
  Point2 p_L;  ///< the slot's constant desired point in the leader frame
  bool own_odometry = false;  ///< controls on its odometry pose
};

}  // namespace

struct Simulation::Impl {
  Scenario sc;
  std::unique_ptr<physics::Backend> backend;
  FaultyBackend* faulty = nullptr;  ///< backend, if any fault is configured
  std::unique_ptr<world::OccupancyWorld> world;
  std::vector<sensors::WheelOdometry> odometry;  ///< one per robot
  double t_s = 0.0;  ///< the sim clock the robot adapters read
  // The leader's reactive navigator (driver = reactive_nav).
  std::unique_ptr<nav::SimulatedRobot> leader_iface;
  std::unique_ptr<nav::ReactiveLeader> leader_nav;
  std::unique_ptr<sensors::LaserSimulator> laser;
  std::vector<std::size_t> laser_carriers;    ///< backend indices
  std::vector<Rng> laser_rng;                 ///< one per carrier
  std::vector<sensors::LaserScan> last_scan;  ///< per carrier, the newest
  /// Odometry is integrated only for robots whose odometry something reads
  /// (the robot controlling on it, its followers' link, the navigator, or
  /// an observer): a 10 000-robot swarm on ground truth skips it.
  std::vector<char> need_odometry;  ///< per robot
  double footprint_radius = 0.0;    ///< circumscribed circle [m]
  std::vector<Follower> followers;
  std::vector<std::size_t> order;  ///< follower indices, leaders first
  std::vector<Observer*> observers;
  std::function<void(double, double)> progress;
  // Clearance scratch: footprint centres and their order along x.
  std::vector<Point2> centres;
  std::vector<std::size_t> by_x;
  std::vector<double> nearest;

  void updateClearance(const std::vector<Pose2>& poses);
};

namespace {

/// Updates every follower's minimum clearance: the distance from its
/// footprint's circumscribed circle to the nearest wall (the world's
/// distance map) and to other robots' circles. Robots are swept along x
/// and pairs farther apart than kClearanceReach_m are skipped, so the cost
/// is linear in the number of robots for spread-out formations.
constexpr double kClearanceReach_m = 1.0;
}  // namespace

void Simulation::Impl::updateClearance(const std::vector<Pose2>& poses) {
  Impl& m = *this;
  const std::size_t n = poses.size();
  const double cx = m.sc.burger.chassis_x_m, r = m.footprint_radius;
  m.centres.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& p = poses[i];
    m.centres[i] = {p.x + cx * std::cos(p.theta), p.y + cx * std::sin(p.theta)};
  }
  if (m.by_x.size() != n) {
    m.by_x.resize(n);
    for (std::size_t i = 0; i < n; ++i) m.by_x[i] = i;
  }
  insertionSortBy(m.by_x, [&m](std::size_t i) { return m.centres[i].x; });
  // Nearest other robot within reach, for every robot.
  nearest.assign(n, std::numeric_limits<double>::infinity());
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = m.by_x[a];
    const Point2& ci = m.centres[i];
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = m.by_x[b];
      const Point2& cj = m.centres[j];
      if (cj.x - ci.x > kClearanceReach_m) break;
      const double dy = cj.y - ci.y;
      if (std::abs(dy) > kClearanceReach_m) continue;
      const double d2 = (cj.x - ci.x) * (cj.x - ci.x) + dy * dy;
      nearest[i] = std::min(nearest[i], d2);
      nearest[j] = std::min(nearest[j], d2);
    }
  }
  for (auto& fo : m.followers) {
    const Point2& c = m.centres[fo.robot];
    double clear = std::sqrt(nearest[fo.robot]) - 2.0 * r;
    if (m.world) clear = std::min(clear, m.world->clearance(c.x, c.y) - r);
    fo.min_clearance = std::min(fo.min_clearance, clear);
  }
}

Simulation::Simulation(const Scenario& sc) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.sc = sc;
  if (sc.scenario.backend == "ode")
    m.backend = std::make_unique<physics::OdeBackend>(sc.burger, sc.ode);
  else
    m.backend = std::make_unique<physics::KinematicBackend>(sc.burger);
  if (!sc.world_path.empty()) {
    m.world = std::make_unique<world::OccupancyWorld>(
        world::OccupancyWorld::load(sc.world_path));
    for (const world::Box& b : m.world->wallBoxes())
      m.backend->addStaticBox(b.x_min, b.y_min, b.x_max, b.y_max,
                              m.world->wallHeight());
  }
  m.footprint_radius =
      std::hypot(0.5 * sc.burger.length_m, 0.5 * sc.burger.width_m);
  const auto seed = static_cast<std::uint64_t>(sc.scenario.seed);
  using config::lower;
  // The odometry of a robot with a wheel-model mismatch integrates with the
  // wrong wheels too.
  const auto odometryOf = [&sc](const std::string& lname) {
    sensors::OdometryParams p = sc.odometry;
    if (sc.faults.mismatch() && namesRobot(sc.faults.mismatch_robots, lname)) {
      p.wheel_radius_m *= 1.0 + sc.faults.wheel_radius_error;
      p.wheel_separation_m *= 1.0 + sc.faults.wheel_separation_error;
    }
    return p;
  };
  m.backend->addRobot(sc.leader.start);
  m.odometry.reserve(1 + sc.followers.size());
  m.odometry.emplace_back(
      odometryOf(kLeaderName), sc.leader.start,
      Rng::stream(seed, std::string("odometry/") + kLeaderName));

  std::map<std::string, std::size_t> robot_of;  // lower-cased name -> index
  robot_of[kLeaderName] = 0;
  const double control_dt = 1.0 / sc.scenario.control_rate_hz;
  for (const auto& f : sc.followers) {
    Follower fo;
    fo.robot = m.backend->addRobot(f.start);
    m.odometry.emplace_back(odometryOf(lower(f.name)), f.start,
                            Rng::stream(seed, "odometry/" + lower(f.name)));
    robot_of[lower(f.name)] = fo.robot;
    // The noise keeps the stream it had before the link model; loss and
    // jitter draw from a stream of their own.
    fo.link = std::make_unique<sensors::LeaderLink>(
        sc.link, Rng::stream(seed, "link/" + lower(f.name)),
        Rng::stream(seed, "link/" + lower(f.name) + "/channel"),
        1e-9 * control_dt);
    fo.stats.threshold = sc.metrics.settle_threshold_m;
    fo.p_L = f.slot.p_L();
    fo.own_odometry = f.pose_source == "odometry";
    m.followers.push_back(std::move(fo));
  }
  m.need_odometry.assign(m.backend->robotCount(), 0);
  const bool broadcast_odometry = sc.link.state_source == "odometry";
  for (std::size_t i = 0; i < sc.followers.size(); ++i) {
    Follower& fo = m.followers[i];
    fo.leader_robot = robot_of.at(lower(sc.followers[i].leader));
    if (fo.own_odometry) m.need_odometry[fo.robot] = 1;
    if (broadcast_odometry) m.need_odometry[fo.leader_robot] = 1;
  }

  // Faults: the plant behind a wrapper, only if one is configured (the
  // common case keeps the direct calls).
  if (sc.faults.slip() &&
      !m.backend->setWheelFriction(0, sc.burger.wheel_friction))
    throw InputError(sc.source, "faults", "slip_robots", "",
                     "no slip on the " + sc.scenario.backend +
                         " backend (wheel slip needs backend = ode)");
  if (sc.faults.any()) {
    std::vector<RobotFaults> rf(m.backend->robotCount());
    for (std::size_t r = 0; r < rf.size(); ++r) {
      const std::string name =
          r == 0 ? std::string(kLeaderName) : lower(sc.followers[r - 1].name);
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
  // (after the fault wrapper: the adapters drive what the plant is).
  for (std::size_t i = 0; i < sc.followers.size(); ++i) {
    Follower& fo = m.followers[i];
    const FollowerParams& f = sc.followers[i];
    fo.iface = std::make_unique<nav::SimulatedRobot>(
        *m.backend, fo.robot, &m.odometry[fo.robot],
        fo.own_odometry ? nav::SimulatedRobot::Localization::odometry
                        : nav::SimulatedRobot::Localization::ground_truth,
        &m.t_s);
    follower::FollowerConfig cfg;
    cfg.slot = f.slot;
    cfg.saturation = sc.saturation;
    fo.component = std::make_unique<follower::FollowerComponent>(
        *fo.iface, cfg, formation::makeEstimator(f.estimator, sc.estimators),
        formation::makeController(f.controller, sc.controllers));
  }

  // Lasers.
  for (std::size_t r = 0; r < m.backend->robotCount(); ++r) {
    const std::string name =
        r == 0 ? std::string(kLeaderName) : lower(sc.followers[r - 1].name);
    if (!namesRobot(sc.laser.carriers, name)) continue;
    m.laser_carriers.push_back(r);
    m.laser_rng.push_back(Rng::stream(seed, "laser/" + name));
  }
  if (!m.laser_carriers.empty())
    m.laser =
        std::make_unique<sensors::LaserSimulator>(sc.laser, m.world.get());
  m.last_scan.resize(m.laser_carriers.size());

  // The leader's navigator: MRPT's reactive navigation on the leader's
  // odometry and laser (the loader checked that it carries one, carrier 0).
  if (sc.leader.trajectory.driver == nav::kReactiveNavDriver) {
    m.need_odometry[0] = 1;
    m.leader_iface = std::make_unique<nav::SimulatedRobot>(
        *m.backend, 0, &m.odometry[0],
        nav::SimulatedRobot::Localization::odometry, &m.t_s);
    nav::NavFootprint shape;
    shape.length_m = sc.burger.length_m;
    shape.width_m = sc.burger.width_m;
    shape.centre_x_m = sc.burger.chassis_x_m;
    m.leader_nav = std::make_unique<nav::ReactiveLeader>(
        *m.leader_iface, sc.leader.nav, sc.nav_config_path, shape);
  }

  // Leaders before their followers: repeated passes over the config order
  // keep the order stable and deterministic (the loader rejected cycles).
  std::vector<bool> placed(m.backend->robotCount(), false);
  placed[0] = true;
  while (m.order.size() < m.followers.size()) {
    for (std::size_t i = 0; i < m.followers.size(); ++i) {
      const Follower& fo = m.followers[i];
      if (!placed[fo.robot] && placed[fo.leader_robot]) {
        placed[fo.robot] = true;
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

const world::OccupancyWorld* Simulation::world() const {
  return impl_->world.get();
}

std::vector<std::string> Simulation::robotNames() const {
  std::vector<std::string> names{kLeaderName};
  for (const auto& f : impl_->sc.followers) names.push_back(f.name);
  return names;
}

Result Simulation::run() {
  Impl& m = *impl_;
  const Scenario& sc = m.sc;
  physics::Backend& backend = *m.backend;
  const std::size_t n_robots = backend.robotCount();
  const double control_dt = 1.0 / sc.scenario.control_rate_hz;
  const auto n_ticks = static_cast<std::size_t>(
      std::llround(sc.scenario.duration_s * sc.scenario.control_rate_hz));
  const double broadcast_dt = 1.0 / sc.link.rate_hz;
  const bool broadcast_odometry = sc.link.state_source == "odometry";

  std::vector<Pose2> poses(n_robots), odo_poses(n_robots);
  std::vector<Twist2> twists(n_robots);
  // cos/sin of every robot's true heading this tick, computed once.
  std::vector<double> cos_th(n_robots), sin_th(n_robots);
  std::vector<sensors::LaserScan> scans;
  std::vector<sensors::Footprint> footprints;
  // Scans are taken at multiples of the laser period (on the control
  // clock), and only when something reads them.
  PeriodicSchedule scan_due(1.0 / sc.laser.rate_hz, 1e-9 * control_dt);
  const auto clearance_every = static_cast<std::size_t>(
      std::max<long long>(1, std::llround(sc.scenario.control_rate_hz /
                                          sc.metrics.clearance_rate_hz)));
  std::vector<FollowerSample> samples(m.followers.size());
  const bool observed = !m.observers.empty();
  std::vector<char> need_odometry = m.need_odometry;
  if (observed) need_odometry.assign(n_robots, 1);
  const bool any_odometry =
      std::find(need_odometry.begin(), need_odometry.end(), 1) !=
      need_odometry.end();
  std::vector<sensors::LinkMessage> inbox;
  std::vector<formation::LeaderMeasurement> inbox_msgs;
  // Robots that others follow, and the state each broadcasts this tick:
  // with state_source = odometry its odometry pose and its mean wheel speeds
  // since its previous broadcast (a robot publishing its odometry).
  std::vector<char> broadcaster(n_robots, 0);
  for (const Follower& fo : m.followers) broadcaster[fo.leader_robot] = 1;
  std::vector<sensors::LinkMessage> broadcast_state(n_robots);
  std::vector<sensors::WheelOdometry::Counts> last_counts(n_robots);
  double last_broadcast_t = 0.0;

  PeriodicSchedule broadcast_due(broadcast_dt, 1e-9 * control_dt);
  std::size_t next_progress = 0;
  const auto wall0 = std::chrono::steady_clock::now();

  const bool navigating = m.leader_nav != nullptr;
  const bool need_scans = m.laser && (observed || navigating);
  double leader_path = 0.0;
  Pose2 leader_prev = backend.pose(0);

  for (std::size_t k = 0; k <= n_ticks; ++k) {
    // k / rate (not k * dt) so that tick times print as the decimals they
    // are (37.41, not 37.410000000000004).
    const double t = static_cast<double>(k) / sc.scenario.control_rate_hz;
    m.t_s = t;
    // A broadcast is due when its instant j * broadcast_dt has been reached
    // (up to rounding); with a broadcast rate above the control rate only
    // the newest is kept, as a receiver polling its socket would.
    const bool broadcast = broadcast_due.due(t);

    // Fault windows switch at the tick, before any command.
    if (m.faulty) m.faulty->setTime(t);
    // Sensors first: odometry integrates the wheel rotation since t_k-1.
    if (any_odometry) {
      for (std::size_t i = 0; i < n_robots; ++i) {
        if (!need_odometry[i]) continue;
        if (k > 0) m.odometry[i].update(backend.wheelAngles(i), control_dt);
        odo_poses[i] = m.odometry[i].pose();
      }
    }
    if (broadcast && broadcast_odometry) {
      for (std::size_t i = 0; i < n_robots; ++i) {
        if (!broadcaster[i]) continue;
        const sensors::WheelOdometry& od = m.odometry[i];
        broadcast_state[i].pose = odo_poses[i];
        broadcast_state[i].twist =
            od.twistSince(last_counts[i], t - last_broadcast_t);
        last_counts[i] = od.counts();
      }
      last_broadcast_t = t;
    }

    // Lasers: scans at multiples of the laser period (on the control
    // clock), taken only if something reads them.
    scans.clear();
    if (need_scans && scan_due.due(t)) {
      for (std::size_t i = 0; i < n_robots; ++i) poses[i] = backend.pose(i);
      const double hl = 0.5 * sc.burger.length_m, hw = 0.5 * sc.burger.width_m;
      for (std::size_t c = 0; c < m.laser_carriers.size(); ++c) {
        const std::size_t r = m.laser_carriers[c];
        footprints.clear();
        for (std::size_t j = 0; j < n_robots; ++j) {
          if (j == r) continue;
          const Pose2& p = poses[j];
          footprints.push_back(
              {compose(p, {sc.burger.chassis_x_m, 0.0, 0.0}), hl, hw});
        }
        sensors::LaserScan& s = m.last_scan[c];
        s.robot = r;
        s.t_s = t;
        m.laser->scan(poses[r], footprints, m.laser_rng[c], s);
        if (observed) scans.push_back(s);
      }
      if (navigating) m.leader_iface->setScan(&m.last_scan[0], &sc.laser);
    }

    // The leader's driver.
    if (navigating)
      m.leader_nav->tick(t);
    else
      backend.setCommand(0, nav::trajectoryTwist(sc.leader.trajectory, t));
    poses[0] = backend.pose(0);
    twists[0] = backend.twist(0);
    backend.headingCosSin(0, cos_th[0], sin_th[0]);
    leader_path +=
        std::hypot(poses[0].x - leader_prev.x, poses[0].y - leader_prev.y);
    leader_prev = poses[0];

    for (std::size_t oi : m.order) {
      Follower& fo = m.followers[oi];
      const FollowerParams& fp = sc.followers[oi];
      const formation::Slot& slot = fp.slot;
      const Pose2 X_WF = backend.pose(fo.robot);
      backend.headingCosSin(fo.robot, cos_th[fo.robot], sin_th[fo.robot]);
      // Its leader's broadcast, if one is due, into its link; then every
      // message that has arrived, oldest stamp first.
      if (broadcast) {
        sensors::LinkMessage sent;
        sent.stamp_s = t;
        const std::size_t lr = fo.leader_robot;
        if (broadcast_odometry) {
          sent.pose = broadcast_state[lr].pose;
          sent.twist = broadcast_state[lr].twist;
        } else {
          sent.pose = poses[lr];
          sent.twist = twists[lr];
        }
        fo.link->send(sent);
      }
      inbox.clear();
      inbox_msgs.clear();
      fo.link->receive(t, inbox);
      for (const sensors::LinkMessage& z : inbox) {
        formation::LeaderMeasurement& msg = inbox_msgs.emplace_back();
        msg.stamp_s = z.stamp_s;
        msg.state.pose = z.pose;
        msg.state.twist = z.twist;
      }
      // Estimator (every arrived message), control law and command,
      // through the robot's CRobot2NavInterface.
      const follower::FollowerStep st =
          fo.component->step(t, inbox_msgs.data(), inbox_msgs.size());
      poses[fo.robot] = X_WF;
      twists[fo.robot] = backend.twist(fo.robot);

      // Ground-truth metrics.
      const std::size_t lr = fo.leader_robot;
      const formation::TrackingError e_true = formation::trackingError(
          poses[lr], cos_th[lr], sin_th[lr], twists[lr], X_WF, cos_th[fo.robot],
          sin_th[fo.robot], fo.p_L, slot.offset_m);
      const double err = e_true.norm();
      fo.stats.add(t, err);
      if (observed) {
        FollowerSample& s = samples[oi];
        s.follower = oi;
        s.x_e_m = e_true.x_e;
        s.y_e_m = e_true.y_e;
        s.error_m = err;
        const auto sm =
            formation::measureSlot(poses[fo.leader_robot], X_WF, slot.offset_m);
        s.separation_m = sm.separation_m;
        s.bearing_rad = sm.bearing_rad;
        s.command = st.command;
        s.estimate_valid = st.estimate_valid;
        s.estimate = fo.component->estimator().state();
      }
    }

    if (k % clearance_every == 0) m.updateClearance(poses);

    if (observed) {
      TickView view{t, &poses, &twists, &odo_poses, &samples};
      view.scans = &scans;
      view.odometry_state = &m.odometry;
      for (Observer* o : m.observers) o->onTick(view);
    }
    if (m.progress && k >= next_progress) {
      m.progress(t, sc.scenario.duration_s);
      next_progress = k + std::max<std::size_t>(1, n_ticks / 100);
    }
    if (k < n_ticks) backend.advance(control_dt);
  }

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0)
          .count();
  Result r;
  r.ticks = n_ticks + 1;
  r.sim_time_s = static_cast<double>(n_ticks) / sc.scenario.control_rate_hz;
  r.wall_time_s = wall;
  r.real_time_factor = wall > 0.0 ? r.sim_time_s / wall
                                  : std::numeric_limits<double>::infinity();
  r.collisions = backend.collisions();
  r.collisions_modelled = backend.modelsContacts();
  r.leader.driver = sc.leader.trajectory.driver;
  r.leader.path_length_m = leader_path;
  if (m.leader_nav) {
    r.leader.waypoints_total = m.leader_nav->waypointsTotal();
    r.leader.waypoints_reached = m.leader_nav->waypointsReached();
    r.leader.navigation_finished = m.leader_nav->finished();
    r.leader.navigation_failed = m.leader_nav->failed();
    r.leader.events = m.leader_iface->events();
  }
  for (std::size_t i = 0; i < m.followers.size(); ++i) {
    const ErrorStats& st = m.followers[i].stats;
    const FollowerParams& fp = sc.followers[i];
    FollowerResult fr;
    fr.name = fp.name;
    fr.leader = fp.leader;
    fr.controller = fp.controller;
    fr.estimator = fp.estimator;
    fr.settle_threshold_m = st.threshold;
    fr.settle_time_s = st.settled_since;
    fr.rms_error_m =
        st.n ? std::sqrt(st.sum_sq / static_cast<double>(st.n)) : 0.0;
    const std::size_t n_steady = st.n - st.n_at_last_above;
    fr.steady_rms_error_m =
        n_steady ? std::sqrt((st.sum_sq - st.sum_sq_at_last_above) /
                             static_cast<double>(n_steady))
                 : std::numeric_limits<double>::quiet_NaN();
    fr.max_error_m = st.max;
    fr.final_error_m = st.last;
    fr.min_clearance_m = m.followers[i].min_clearance;
    r.followers.push_back(fr);
  }
  return r;
}

}  // namespace formsim::sim
