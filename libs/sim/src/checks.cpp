#include "formsim/sim/checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/params.h"
#include "formsim/formation/registry.h"
#include "formsim/sim/scenario.h"
#include "formsim/world/world.h"

namespace formsim::sim {

namespace {

using config::formatReal;

struct Bound {
  double lo, hi;
  const char* why;
};

/// Bounds tighter than kMaxScenarioMagnitude, by key (any section with
/// that key) or by "section.key".
const std::map<std::string, Bound>& bounds() {
  constexpr double P = kMaxPosition_m;
  static const std::map<std::string, Bound> b{
      {"scenario.physics_dt_s", {1e-5, 0.05, "a sane physics step"}},
      {"scenario.duration_s", {0, 1e300, ""}},  // bounded by its tick count
      {"x_m", {-P, P, "start positions within 1e4 m of W's origin"}},
      {"y_m", {-P, P, "start positions within 1e4 m of W's origin"}},
      {"theta_rad", {-100, 100, "a start heading within 100 rad"}},
      {"separation_m", {0, P, "a slot within 1e4 m"}},
      {"leader.v_mps", {-10, 10, "a leader speed within 10 m/s"}},
      {"leader.w_radps", {-100, 100, "a leader yaw rate within 100 rad/s"}},
      {"leader.s_amplitude_radps",
       {-100, 100, "a leader yaw rate within 100 rad/s"}},
      {"leader.turn_radius_m", {0, P, "a loop within 1e4 m"}},
      {"leader.straight_m", {0, P, "a loop within 1e4 m"}},
      {"leader.nav_tolerance_m", {0, P, "a tolerance within 1e4 m"}},
      {"burger.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_width_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.length_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.width_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.height_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.chassis_x_m", {-10, 10, "a robot of at most 10 m"}},
      {"burger.com_height_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.caster_x_m", {-10, 10, "a robot of at most 10 m"}},
      {"burger.caster_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_mass_kg", {0, 1000, "a robot of at most 1000 kg"}},
      {"burger.mass_kg", {0, 1000, "a robot of at most 1000 kg"}},
      {"burger.max_wheel_radps", {0, 1e4, "wheel speeds within 1e4 rad/s"}},
      {"burger.max_wheel_accel_radps2",
       {0, 1e4, "wheel accelerations within 1e4 rad/s^2"}},
      {"burger.max_wheel_torque_Nm", {0, 1e4, "torques within 1e4 N m"}},
      {"burger.wheel_friction", {0, 1000, "a friction within 1000"}},
      {"burger.caster_friction", {0, 1000, "a friction within 1000"}},
      {"burger.body_friction", {0, 1000, "a friction within 1000"}},
      {"faults.slip_mu", {0, 1000, "a friction within 1000"}},
      {"saturation.max_wheel_radps", {0, 1e4, "wheel speeds within 1e4 rad/s"}},
      {"saturation.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"saturation.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"odometry.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"odometry.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"laser.mount_x_m", {-10, 10, "a mount within 10 m of the robot"}},
      {"laser.mount_y_m", {-10, 10, "a mount within 10 m of the robot"}},
      {"laser.mount_z_m", {0, 10, "a mount within 10 m of the robot"}},
      {"ode.cfm", {0, 1, "a constraint force mixing of at most 1"}},
      {"ode.contact_cfm", {0, 1, "a constraint force mixing of at most 1"}},
  };
  return b;
}

/// Visits one section's params and checks every number against bounds().
class Checker final : public params::Visitor {
 public:
  Checker(const config::IniDocument& doc, std::string section)
      : doc_(doc),
        section_(std::move(section)),
        lsec_(config::lower(section_)) {}

  void real(const char* key, double& value, const char* unit, const char*,
            params::Range) override {
    check(key, value, unit);
  }
  void integer(const char*, std::int64_t&, const char*, const char*,
               params::Range) override {}  // their ranges are finite already
  void flag(const char*, bool&, const char*) override {}
  void text(const char*, std::string&, const char*) override {}
  void choice(const char*, std::string&, const std::vector<std::string>&,
              const char*) override {}
  void textList(const char*, std::vector<std::string>&, const char*) override {}
  void realList(const char* key, std::vector<double>& value, const char* unit,
                const char*) override {
    for (double v : value)
      if (!(std::fabs(v) <= kMaxPosition_m))
        fail(key, formatReal(v),
             std::string("a list of numbers [") + unit +
                 "] each within [-10000, 10000] (positions within 1e4 m of "
                 "W's origin)");
  }

 private:
  void check(const char* key, double v, const char* unit) const {
    const auto& b = bounds();
    auto it = b.find(lsec_ + "." + key);
    if (it == b.end()) it = b.find(key);
    double lo = -kMaxScenarioMagnitude, hi = kMaxScenarioMagnitude;
    std::string why = "no number beyond 1e6 in a scenario";
    if (it != b.end()) {
      lo = it->second.lo;
      hi = it->second.hi;
      why = it->second.why;
    }
    if (v >= lo && v <= hi) return;
    fail(key, formatReal(v),
         std::string("a number [") + unit + "] in [" + formatReal(lo) + ", " +
             formatReal(hi) + "] (" + why + ")");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& expected) const {
    throw InputError(doc_.originOf(section_, key), section_, key, value,
                     expected);
  }

  const config::IniDocument& doc_;
  std::string section_, lsec_;
};

/// Rate gains [1/s] of a control law at most the control rate.
class GainChecker final : public params::Visitor {
 public:
  GainChecker(const config::IniDocument& doc, std::string section,
              double control_hz)
      : doc_(doc), section_(std::move(section)), control_(control_hz) {}
  void real(const char* key, double& value, const char* unit, const char*,
            params::Range) override {
    if (std::string(unit) != "1/s" || value <= control_) return;
    throw InputError(
        doc_.originOf(section_, key), section_, key, formatReal(value),
        "at most [scenario] control_rate_hz = " + formatReal(control_) +
            " 1/s (a larger gain overshoots within one control "
            "period)");
  }
  void integer(const char*, std::int64_t&, const char*, const char*,
               params::Range) override {}
  void flag(const char*, bool&, const char*) override {}
  void text(const char*, std::string&, const char*) override {}
  void choice(const char*, std::string&, const std::vector<std::string>&,
              const char*) override {}
  void textList(const char*, std::vector<std::string>&, const char*) override {}
  void realList(const char*, std::vector<double>&, const char*,
                const char*) override {}

 private:
  const config::IniDocument& doc_;
  std::string section_;
  double control_;
};

template <class P>
void checkSection(const config::IniDocument& doc, const std::string& section,
                  P p) {  // a copy: visit() takes references
  Checker c(doc, section);
  p.visit(c);
}

/// Every key of a Params struct with its value as text.
class Values final : public params::Visitor {
 public:
  std::map<std::string, std::string> v;
  void real(const char* k, double& x, const char*, const char*,
            params::Range) override {
    v[k] = formatReal(x);
  }
  void integer(const char* k, std::int64_t& x, const char*, const char*,
               params::Range) override {
    v[k] = std::to_string(x);
  }
  void flag(const char* k, bool& x, const char*) override {
    v[k] = x ? "true" : "false";
  }
  void text(const char* k, std::string& x, const char*) override { v[k] = x; }
  void choice(const char* k, std::string& x, const std::vector<std::string>&,
              const char*) override {
    v[k] = x;
  }
  void realList(const char* k, std::vector<double>& x, const char*,
                const char*) override {
    std::string s;
    for (double d : x) s += formatReal(d) + " ";
    v[k] = s;
  }
  void textList(const char* k, std::vector<std::string>& x,
                const char*) override {
    std::string s;
    for (const auto& t : x) s += t + " ";
    v[k] = s;
  }
};

template <class P>
std::map<std::string, std::string> valuesOf(P p) {  // a copy: visit() mutates
  Values v;
  p.visit(v);
  return v.v;
}

/// Throws for the first key of `section` in `dead` (key -> why it has no
/// effect) that the document sets to a value other than its default.
template <class P>
void rejectDead(const config::IniDocument& doc, const std::string& section,
                const P& loaded,
                const std::map<std::string, std::string>& dead) {
  if (dead.empty() || !doc.hasSection(section)) return;
  const auto now = valuesOf(loaded);
  const auto defaults = valuesOf(P{});
  for (const std::string& key : doc.keys(section)) {
    const std::string k = config::lower(key);
    const auto it = dead.find(k);
    if (it == dead.end()) continue;
    const auto n = now.find(k), d = defaults.find(k);
    if (n == now.end() || d == defaults.end() || n->second == d->second)
      continue;
    throw InputError(doc.originOf(section, key), section, key, n->second,
                     "no '" + k + "' here: it has no effect, " + it->second +
                         " (remove it, or leave it at its default " +
                         d->second + ")");
  }
}

std::string joinNames(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i)
    s += (i ? (i + 1 == v.size() ? " or " : ", ") : "") + v[i];
  return s;
}

}  // namespace

void checkFollowerBounds(const config::IniDocument& doc,
                         const FollowerParams& f) {
  checkSection(doc, f.name, f);
}

void checkNoDeadKeys(const Scenario& sc, const config::IniDocument& doc) {
  // [leader]: which trajectory keys each open-loop driver reads (a driver
  // not listed here, e.g. a newer one, is not checked).
  static const std::map<std::string, std::vector<std::string>> kTrajectoryKeys{
      {"v_mps", {"constant", "rounded", "s_shape"}},
      {"w_radps", {"constant"}},
      {"turn_radius_m", {"rounded"}},
      {"straight_m", {"rounded"}},
      {"s_period_s", {"s_shape"}},
      {"s_amplitude_radps", {"s_shape"}},
      {"start_delay_s", {"constant", "rounded", "s_shape", "path"}},
      {"path", {"path"}},
      {"path_v_mps", {"path"}},
      {"path_w_radps", {"path"}},
  };
  static const std::vector<std::string> kNavKeys{
      "nav_waypoints_m",      "nav_tolerance_m", "nav_rate_hz",
      "nav_config",           "nav_margin_m",    "nav_waypoint_timeout_s",
      "nav_skip_unreachable", "nav_max_leg_m",   "nav_max_v_mps"};
  std::map<std::string, std::string> dead;
  const auto leaderDead = [&](const std::string& section,
                              const LeaderParams& leader) {
    const std::string& driver = leader.trajectory.driver;
    dead.clear();
    if (driver == nav::kReactiveNavDriver) {
      for (const auto& [key, drivers] : kTrajectoryKeys)
        dead[key] =
            "driver = reactive_nav steers the leader with MRPT's navigator "
            "(only driver = " +
            joinNames(drivers) + " reads it)";
    } else {
      bool known = false;
      for (const auto& [key, drivers] : kTrajectoryKeys)
        known = known || std::find(drivers.begin(), drivers.end(), driver) !=
                             drivers.end();
      if (known) {
        for (const auto& [key, drivers] : kTrajectoryKeys)
          if (std::find(drivers.begin(), drivers.end(), driver) ==
              drivers.end())
            dead[key] =
                "driver = " + driver +
                " does not read it (only driver = " + joinNames(drivers) +
                " does)";
        for (const auto& key : kNavKeys)
          dead[key] = "driver = " + driver +
                      " is an open-loop trajectory (only driver = reactive_nav "
                      "reads the nav_* keys)";
      }
    }
    rejectDead(doc, section, leader, dead);
  };
  forEachLeader(sc, leaderDead);

  // [burger] and [ode]: the kinematic backend reads only the wheel geometry
  // (and length_m, width_m, chassis_x_m: the footprint for the laser,
  // clearances and the navigator; height_m: the robots of the 3-D scene).
  dead.clear();
  dead["encoder_ticks_per_rev"] =
      "the odometry's encoders are [odometry] ticks_per_rev";
  const bool kinematic = sc.scenario.backend == "kinematic";
  if (kinematic) {
    static const std::set<std::string> kKinematicBurger{
        "wheel_radius_m",
        "wheel_separation_m",
        "length_m",
        "width_m",
        "height_m",
        "chassis_x_m",
        "encoder_ticks_per_rev"};
    for (const auto& [key, value] : valuesOf(sc.burger))
      if (!kKinematicBurger.count(key))
        dead[key] =
            "backend = kinematic moves ideal unicycles (only backend = ode "
            "models it)";
  }
  rejectDead(doc, "burger", sc.burger, dead);
  dead.clear();
  if (kinematic)
    for (const auto& [key, value] : valuesOf(sc.ode))
      dead[key] =
          "backend = kinematic has no ODE solver (only backend = ode reads "
          "[ode])";
  rejectDead(doc, "ode", sc.ode, dead);
}

namespace {

/// Micrometres, 6 significant digits: MRPT's float grid limits make exact
/// figures noisy (-0.0499999225 for -0.05).
std::string shortReal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", std::round(v * 1e6) / 1e6 + 0.0);
  return buf;
}

/// Where the nearest wall of `w` to (x, y) is, for messages.
std::string nearestObstacle(const world::OccupancyWorld& w, double x,
                            double y) {
  const auto& boxes = w.wallBoxes();
  std::size_t best = boxes.size();
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const auto& b = boxes[k];
    const double dx = std::max({b.x_min - x, 0.0, x - b.x_max});
    const double dy = std::max({b.y_min - y, 0.0, y - b.y_max});
    const double d = std::hypot(dx, dy);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  if (best == boxes.size()) return "nothing";
  const auto& b = boxes[best];
  const std::string box = "[" + shortReal(b.x_min) + ", " + shortReal(b.x_max) +
                          "] x [" + shortReal(b.y_min) + ", " +
                          shortReal(b.y_max) + "] m";
  if (best >= w.cellBoxCount()) {
    const auto m = w.bounds();
    return "the map border (border_walls: outside the map [" +
           shortReal(m.x_min) + ", " + shortReal(m.x_max) + "] x [" +
           shortReal(m.y_min) + ", " + shortReal(m.y_max) + "] m)";
  }
  // The cell of the box nearest to the point.
  const double r = w.resolution();
  const auto m = w.bounds();
  const double px = std::clamp(x, b.x_min, b.x_max - 1e-9 * r);
  const double py = std::clamp(y, b.y_min, b.y_max - 1e-9 * r);
  const long i = static_cast<long>(std::floor((px - m.x_min) / r));
  const long j = static_cast<long>(std::floor((py - m.y_min) / r));
  return "the occupied cell (" + std::to_string(i) + ", " + std::to_string(j) +
         ") at [" + shortReal(m.x_min + i * r) + ", " +
         shortReal(m.x_min + (i + 1) * r) + "] x [" +
         shortReal(m.y_min + j * r) + ", " + shortReal(m.y_min + (j + 1) * r) +
         "] m, part of the wall box " + box;
}

}  // namespace

void checkScenarioWorld(const Scenario& sc, const world::OccupancyWorld& w,
                        const config::IniDocument& doc) {
  const double R = sc.burger.footprintRadius();
  const double cx = sc.burger.chassis_x_m;
  const std::string world = sc.scenario.world;
  const std::string disc = "the Burger's footprint, a disc of radius " +
                           shortReal(R) + " m ([burger] length_m, width_m)";
  const auto checkStart = [&](const std::string& section, const Pose2& p) {
    const double x = p.x + cx * std::cos(p.theta);
    const double y = p.y + cx * std::sin(p.theta);
    const double c = w.clearance(x, y);
    if (c >= R) return;
    // Name the pose key an override set, if any (else x_m).
    std::string key = "x_m";
    for (const char* k : {"x_m", "y_m", "theta_rad"})
      if (doc.originOf(section, k) == "--set") {
        key = k;
        break;
      }
    const double value = key == "x_m" ? p.x : key == "y_m" ? p.y : p.theta;
    throw InputError(
        doc.originOf(section, key), section, key, formatReal(value),
        "a start pose in free space: robot '" + section + "' at (" +
            shortReal(p.x) + ", " + shortReal(p.y) + ") heading " +
            shortReal(p.theta) + " rad has " + disc + " around (" +
            shortReal(x) + ", " + shortReal(y) + ") overlapping " +
            nearestObstacle(w, x, y) + " of world " + world +
            " (clearance of the centre " + shortReal(c) + " m < " +
            shortReal(R) + " m)");
  };
  for (std::size_t r = 0; r < robotCount(sc); ++r)
    checkStart(robotName(sc, r), robotStart(sc, r));

  const auto checkWaypoints = [&](const std::string& section,
                                  const LeaderParams& leader) {
    if (leader.trajectory.driver != nav::kReactiveNavDriver) return;
    const auto& wp = leader.nav.waypoints_m;
    const std::size_t n = wp.size() / 2;
    for (std::size_t k = 0; k < n; ++k) {
      const double x = wp[2 * k], y = wp[2 * k + 1];
      const std::string which = "waypoint " + std::to_string(k + 1) + " of " +
                                std::to_string(n) + " at (" + shortReal(x) +
                                ", " + shortReal(y) + ")";
      const auto fail = [&](const std::string& what, double fx, double fy) {
        throw InputError(doc.originOf(section, "nav_waypoints_m"), section,
                         "nav_waypoints_m", shortReal(x) + " " + shortReal(y),
                         "waypoints in free space: " + which + " " + what +
                             " " + nearestObstacle(w, fx, fy) + " of world " +
                             world);
      };
      if (w.occupied(x, y)) fail("lies in", x, y);
      // The footprint's centre is chassis_x_m from the waypoint, in the
      // direction the robot arrives from: does it fit for some heading?
      bool fits = false;
      double best = -1.0, bx = x, by = y;
      for (int a = 0; a < 72 && !fits; ++a) {
        const double t = a * (2.0 * M_PI / 72.0);
        const double px = x + cx * std::cos(t), py = y + cx * std::sin(t);
        const double c = w.clearance(px, py);
        fits = c >= R;
        if (c > best) {
          best = c;
          bx = px;
          by = py;
        }
      }
      if (!fits)
        fail("is where " + disc + " does not fit at any heading (clearance " +
                 shortReal(best) + " m < " + shortReal(R) + " m); it overlaps",
             bx, by);
    }
  };
  forEachLeader(sc, checkWaypoints);
}

void checkScenarioSafety(const Scenario& sc, const config::IniDocument& doc) {
  // [scenario] first: the physics step and the control rate the rest is
  // compared with.
  checkSection(doc, "scenario", sc.scenario);
  const auto fail = [&](const std::string& section, const std::string& key,
                        double value, const std::string& expected) {
    throw InputError(doc.originOf(section, key), section, key,
                     formatReal(value), expected);
  };
  // Rates sampled on the control clock: a faster one would only fire once
  // per control tick anyway.
  const double control = sc.scenario.control_rate_hz;
  const std::string at_most =
      "at most [scenario] control_rate_hz = " + formatReal(control) +
      " Hz (it is sampled on the control clock)";
  if (sc.link.rate_hz > control)
    fail("link", "rate_hz", sc.link.rate_hz, at_most);
  if (sc.laser.rate_hz > control)
    fail("laser", "rate_hz", sc.laser.rate_hz, at_most);
  if (sc.metrics.clearance_rate_hz > control)
    fail("metrics", "clearance_rate_hz", sc.metrics.clearance_rate_hz, at_most);
  // Gains: a rate gain [1/s] of a control law above the control rate
  // overshoots the error within one control period.
  for (const auto& law : formation::controllers().entries()) {
    if (law.section.empty()) continue;
    GainChecker g(doc, law.section, control);
    sc.components.at(law.section).clone()->visit(g);
  }
  // Then every number against its bound.
  checkSection(doc, "leader", sc.leader);
  for (const auto& e : sc.extra_leaders) checkSection(doc, e.name, e.params);
  for (const auto& f : sc.followers) checkSection(doc, f.name, f);
  checkSection(doc, "link", sc.link);
  checkSection(doc, "faults", sc.faults);
  for (const std::string& section : sc.components.sections()) {
    Checker c(doc, section);
    sc.components.at(section).clone()->visit(c);
  }
  checkSection(doc, "metrics", sc.metrics);
  checkSection(doc, "burger", sc.burger);
  checkSection(doc, "ode", sc.ode);
  checkSection(doc, "odometry", sc.odometry);
  checkSection(doc, "laser", sc.laser);
  checkNoDeadKeys(sc, doc);
}

}  // namespace formsim::sim
