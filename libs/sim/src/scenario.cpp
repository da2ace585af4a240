#include "formsim/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"

namespace formsim::sim {

void ScenarioParams::visit(params::Visitor& v) {
  v.text("name", name, "scenario name, reported in summary.json");
  v.real("duration_s", duration_s, "s", "simulated time",
         params::Range::positive());
  v.integer("seed", seed, "-",
            "master seed; every noise stream derives from it (--seed wins)",
            params::Range::nonNegative());
  v.choice("backend", backend, {"kinematic", "ode"},
           "robot dynamics: kinematic (ideal unicycles, exact arcs) or ode "
           "(rigid-body Burgers)");
  v.text("world", world,
         "world .ini (relative to this file); empty: an endless floor");
  v.real("physics_dt_s", physics_dt_s, "s", "fixed physics step",
         params::Range::positive());
  v.real("control_rate_hz", control_rate_hz, "Hz",
         "controller, estimator and metrics rate", params::Range::positive());
  v.textList("followers", followers,
             "follower names; each has a section of its own");
}

bool namesRobot(const std::vector<std::string>& list,
                const std::string& lname) {
  for (const auto& n : list) {
    const std::string l = config::lower(n);
    if (l == "all" || l == lname) return true;
  }
  return false;
}

void LeaderParams::visit(params::Visitor& v) {
  v.real("x_m", start.x, "m", "start position x in W");
  v.real("y_m", start.y, "m", "start position y in W");
  v.real("theta_rad", start.theta, "rad", "start heading in W");
  trajectory.visit(v);
  nav.visit(v);
}

void FollowerParams::visit(params::Visitor& v) {
  v.text("leader", leader,
         "whom it follows: 'leader' or another follower's name");
  v.real("x_m", start.x, "m", "start position x in W");
  v.real("y_m", start.y, "m", "start position y in W");
  v.real("theta_rad", start.theta, "rad", "start heading in W");
  v.real("separation_m", slot.separation_m, "m", "desired separation l",
         params::Range::nonNegative());
  v.real("bearing_rad", slot.bearing_rad, "rad",
         "desired bearing psi, CCW from the leader heading (pi = behind)");
  v.real("offset_m", slot.offset_m, "m",
         "distance d of the control point ahead of the wheel axle",
         params::Range::positive());
  v.choice("controller", controller, formation::controllerNames(),
           "control law");
  v.choice("estimator", estimator, formation::estimatorNames(),
           "leader-state estimator");
  v.choice("pose_source", pose_source, {"odometry", "ground_truth"},
           "the follower's own pose for control: its wheel odometry (as on "
           "the robots) or ground truth (metrics always use ground truth)");
}

void MetricsParams::visit(params::Visitor& v) {
  v.real("settle_threshold_m", settle_threshold_m, "m",
         "settled once the error stays below this to the end",
         params::Range::positive());
  v.real("clearance_rate_hz", clearance_rate_hz, "Hz",
         "rate at which min_clearance_m is sampled (at most the control "
         "rate)",
         params::Range::positive());
}

std::vector<std::string> scenarioSections() {
  return {"scenario",   "leader",   "link",
          "faults",     "lyapunov", "feedback_linearization",
          "saturation", "svsf",     "ekf",
          "metrics",    "burger",   "ode",
          "odometry"};
}

using config::lower;

const char* const kRobotNameRule =
    "a robot name of 1 to 32 characters: a letter, then letters, digits, "
    "'_' or '-'";
const char* const kScenarioNameRule =
    "a scenario name of 1 to 64 characters: letters, digits, spaces and "
    "_ - . +";

bool isValidRobotName(const std::string& name) {
  if (name.empty() || name.size() > 32) return false;
  const auto alpha = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
  };
  if (!alpha(name[0])) return false;
  for (char c : name)
    if (!alpha(c) && !(c >= '0' && c <= '9') && c != '_' && c != '-')
      return false;
  return true;
}

bool isValidScenarioName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
          (c >= '0' && c <= '9') || c == ' ' || c == '_' || c == '-' ||
          c == '.' || c == '+'))
      return false;
  return true;
}

Scenario loadScenario(config::IniDocument& doc) {
  Scenario sc;
  sc.source = doc.source();
  config::load(doc, "scenario", sc.scenario);
  config::load(doc, "leader", sc.leader);
  config::load(doc, "link", sc.link);
  config::load(doc, "faults", sc.faults);
  config::load(doc, "lyapunov", sc.controllers.lyapunov);
  config::load(doc, "feedback_linearization",
               sc.controllers.feedback_linearization);
  config::load(doc, "saturation", sc.saturation);
  config::load(doc, "svsf", sc.estimators.svsf);
  config::load(doc, "ekf", sc.estimators.ekf);
  config::load(doc, "metrics", sc.metrics);
  config::load(doc, "burger", sc.burger);
  config::load(doc, "ode", sc.ode);
  config::load(doc, "odometry", sc.odometry);
  config::load(doc, "laser", sc.laser);
  if (sc.laser.range_min_m >= sc.laser.range_max_m)
    throw InputError(
        doc.originOf("laser", "range_min_m"), "laser", "range_min_m",
        config::formatReal(sc.laser.range_min_m),
        "less than range_max_m = " + config::formatReal(sc.laser.range_max_m));
  sc.ode.step_s = sc.scenario.physics_dt_s;
  if (!sc.scenario.world.empty()) {
    std::filesystem::path w(sc.scenario.world);
    if (w.is_relative())
      w = std::filesystem::path(doc.source()).parent_path() / w;
    sc.world_path = w.lexically_normal().string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(sc.world_path, ec))
      throw InputError(
          doc.originOf("scenario", "world"), "scenario", "world",
          sc.scenario.world,
          "an existing world .ini file (looked for " + sc.world_path + ")");
  }
  if (sc.leader.trajectory.driver == nav::kReactiveNavDriver) {
    const auto& wp = sc.leader.nav.waypoints_m;
    if (wp.empty() || wp.size() % 2 != 0)
      throw InputError(doc.originOf("leader", "nav_waypoints_m"), "leader",
                       "nav_waypoints_m",
                       std::to_string(wp.size()) + " numbers",
                       "x y pairs in W (at least one waypoint) for driver = "
                       "reactive_nav");
    if (sc.leader.nav.rate_hz > sc.scenario.control_rate_hz)
      throw InputError(doc.originOf("leader", "nav_rate_hz"), "leader",
                       "nav_rate_hz", config::formatReal(sc.leader.nav.rate_hz),
                       "at most [scenario] control_rate_hz = " +
                           config::formatReal(sc.scenario.control_rate_hz));
    if (!namesRobot(sc.laser.carriers, kLeaderName))
      throw InputError(doc.originOf("laser", "carriers"), "laser", "carriers",
                       "",
                       "the leader among the carriers: the reactive_nav "
                       "driver senses obstacles with its laser");
    if (sc.leader.nav.config.empty()) {
      sc.nav_config_path = nav::defaultNavConfigPath();
    } else {
      std::filesystem::path c(sc.leader.nav.config);
      if (c.is_relative())
        c = std::filesystem::path(doc.source()).parent_path() / c;
      sc.nav_config_path = c.lexically_normal().string();
      std::error_code ec;
      if (!std::filesystem::is_regular_file(sc.nav_config_path, ec))
        throw InputError(doc.originOf("leader", "nav_config"), "leader",
                         "nav_config", sc.leader.nav.config,
                         "an existing MRPT reactive-navigation .ini (looked "
                         "for " +
                             sc.nav_config_path + ")");
    }
  }
  if (sc.burger.mass_kg <= 2.0 * sc.burger.wheel_mass_kg)
    throw InputError(doc.originOf("burger", "mass_kg"), "burger", "mass_kg",
                     config::formatReal(sc.burger.mass_kg),
                     "more than the two wheels' mass");

  const auto fail = [&](const std::string& section, const std::string& key,
                        const std::string& value, const std::string& what) {
    throw InputError(doc.originOf(section, key), section, key, value, what);
  };

  // Rates: the control period must be a whole number of physics steps.
  const double control_dt = 1.0 / sc.scenario.control_rate_hz;
  const double ratio = control_dt / sc.scenario.physics_dt_s;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6)
    fail("scenario", "physics_dt_s",
         config::formatReal(sc.scenario.physics_dt_s),
         "a step that divides the control period 1/control_rate_hz = " +
             config::formatReal(control_dt) + " s");
  if (sc.scenario.duration_s * sc.scenario.control_rate_hz > 1e9)
    fail("scenario", "duration_s", config::formatReal(sc.scenario.duration_s),
         "at most 1e9 control ticks");

  if (!isValidScenarioName(sc.scenario.name))
    fail("scenario", "name", sc.scenario.name, kScenarioNameRule);
  // Followers: names unique, sections present, not clashing.
  if (sc.scenario.followers.empty())
    fail("scenario", "followers", "", "at least one follower name");
  std::set<std::string> reserved;
  for (const auto& s : scenarioSections()) reserved.insert(s);
  reserved.insert("output");
  std::set<std::string> names;
  for (const auto& name : sc.scenario.followers) {
    if (!isValidRobotName(name))
      fail("scenario", "followers", name, kRobotNameRule);
    const std::string l = lower(name);
    if (reserved.count(l) || l == kLeaderName)
      fail("scenario", "followers", name,
           "follower names other than 'leader' and the built-in sections");
    if (!names.insert(l).second)
      fail("scenario", "followers", name, "unique follower names");
    if (!doc.hasSection(name))
      fail(name, "", "",
           "a section [" + name + "] for follower '" + name +
               "' listed in [scenario] followers");
    FollowerParams f;
    f.name = name;
    config::load(doc, name, f);
    sc.followers.push_back(f);
  }
  // Laser carriers name robots.
  for (const auto& c : sc.laser.carriers) {
    const std::string l = lower(c);
    if (l != kLeaderName && l != "all" && !names.count(l))
      fail("laser", "carriers", c,
           "'leader', 'all' or names listed in [scenario] followers");
  }
  // Each follower's leader resolves, without cycles.
  std::map<std::string, std::string> parent;
  for (const auto& f : sc.followers) {
    const std::string ll = lower(f.leader);
    if (ll != kLeaderName && !names.count(ll))
      fail(f.name, "leader", f.leader,
           "'leader' or the name of another follower");
    if (ll == lower(f.name)) fail(f.name, "leader", f.leader, "not itself");
    parent[lower(f.name)] = ll;
  }
  for (const auto& f : sc.followers) {
    std::string cur = lower(f.name);
    for (size_t hops = 0; cur != kLeaderName; ++hops) {
      if (hops > sc.followers.size())
        fail(f.name, "leader", f.leader,
             "a chain that ends at 'leader' (found a cycle)");
      cur = parent[cur];
    }
  }

  // The link: blackout syntax.
  try {
    sensors::parseBlackouts(sc.link.blackouts);
  } catch (const std::invalid_argument& e) {
    fail("link", "blackouts", sc.link.blackouts, e.what());
  }
  // Faults: robot lists name robots; slip needs friction.
  const auto checkRobots = [&](const char* key,
                               const std::vector<std::string>& list) {
    for (const auto& c : list) {
      const std::string l = lower(c);
      if (l != kLeaderName && l != "all" && !names.count(l))
        fail("faults", key, c,
             "'leader', 'all' or names listed in [scenario] followers");
    }
  };
  checkRobots("mismatch_robots", sc.faults.mismatch_robots);
  checkRobots("slip_robots", sc.faults.slip_robots);
  checkRobots("stall_robots", sc.faults.stall_robots);
  if (!sc.faults.slip_robots.empty() && sc.scenario.backend != "ode") {
    std::string list;
    for (const auto& c : sc.faults.slip_robots)
      list += (list.empty() ? "" : " ") + c;
    fail("faults", "slip_robots", list,
         "an empty list: wheel slip needs friction, which the " +
             sc.scenario.backend +
             " backend does not model ([scenario] backend = ode has it)");
  }
  return sc;
}

void writeScenarioReference(config::IniWriter& w) {
  Scenario sc;
  w.section("scenario", "The run: time, seed, dynamics and rates.");
  sc.scenario.visit(w);
  w.section("leader",
            "The leader: start pose and driver (an open-loop trajectory, or\n"
            "MRPT's reactive navigator through waypoints on its odometry and\n"
            "laser: the nav_* keys).");
  sc.leader.visit(w);
  FollowerParams f;
  f.name = sc.scenario.followers.front();
  w.section(f.name,
            "One section per name in [scenario] followers: start pose, its\n"
            "leader, its slot, control law and estimator.");
  f.visit(w);
  w.section("link",
            "The leader-state broadcast each follower receives from its\n"
            "leader (a follower that others follow broadcasts too): its\n"
            "state at rate_hz, through a link per follower with noise,\n"
            "latency + uniform jitter, independent drops, Gilbert-Elliott\n"
            "burst losses and scheduled blackouts; delivered at the first\n"
            "control tick at or after arrival, in stamp order.");
  sc.link.visit(w);
  w.section("faults",
            "Plant faults: wheel model mismatch (the robot's drive and\n"
            "odometry believe r (1 + e_r), b (1 + e_b)), wheel slip (friction\n"
            "slip_mu in a window, backend = ode) and stalled robots (held in\n"
            "place, commands ignored, in a window). Robot lists: names,\n"
            "'leader', 'all'.");
  sc.faults.visit(w);
  w.section("lyapunov",
            "Lyapunov direct-method law (thesis eq. 3-18, corrected).");
  sc.controllers.lyapunov.visit(w);
  w.section("feedback_linearization",
            "Feedback-linearisation law (thesis eqs. 3-10...3-12, V = -alpha0 "
            "e).");
  sc.controllers.feedback_linearization.visit(w);
  w.section("saturation",
            "Follower command limits (TurtleBot3 Burger); one common scale\n"
            "factor keeps the commanded curvature.");
  sc.saturation.visit(w);
  w.section("svsf",
            "Smooth Variable Structure Filter (thesis eqs. 3-19...3-27).");
  sc.estimators.svsf.visit(w);
  w.section("ekf", "Extended Kalman filter on the unicycle model.");
  sc.estimators.ekf.visit(w);
  w.section("metrics", "Formation metrics (always on ground truth).");
  sc.metrics.visit(w);
  w.section("burger",
            "The TurtleBot3 Burger model (backend = ode; the wheel geometry\n"
            "also drives the kinematic backend's encoders).");
  sc.burger.visit(w);
  w.section("ode",
            "The ODE solver (backend = ode). The physics step is\n"
            "[scenario] physics_dt_s.");
  sc.ode.visit(w);
  w.section("odometry",
            "Wheel odometry of every robot: encoder ticks, the wheel model it\n"
            "integrates with, MRPT motion-model noise per increment (one\n"
            "increment per control tick).");
  sc.odometry.visit(w);
  w.section("laser",
            "The LDS-01 2-D laser (MRPT grid ray casting; robots see each\n"
            "other).");
  sc.laser.visit(w);
}

}  // namespace formsim::sim
