#include "formsim/sim/scenario.h"

#include "formsim/sim/checks.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/share.h"
#include "formsim/world/world.h"

namespace formsim::sim {

namespace {
/// The names of `items` joined with `sep`.
template <class Container>
std::string join(const Container& items, const char* sep) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : sep) + i;
  return out;
}
}  // namespace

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
             "follower names; each has a section of its own (none: the "
             "leader alone)");
  v.textList("extra_leaders", extra_leaders,
             "more leaders, for several formations in one world: names, each "
             "with a section of [leader]'s keys (start pose, driver); "
             "followers may follow them; empty: [leader] alone");
}

std::size_t robotCount(const Scenario& sc) {
  return 1 + sc.followers.size() + sc.extra_leaders.size();
}

const ExtraLeader* extraLeader(const Scenario& sc, std::size_t r) {
  if (r <= sc.followers.size() || r >= robotCount(sc)) return nullptr;
  return &sc.extra_leaders[r - 1 - sc.followers.size()];
}

std::string robotName(const Scenario& sc, std::size_t r) {
  if (r == 0) return kLeaderName;
  if (const ExtraLeader* e = extraLeader(sc, r)) return e->name;
  return sc.followers.at(r - 1).name;
}

const Pose2& robotStart(const Scenario& sc, std::size_t r) {
  if (r == 0) return sc.leader.start;
  if (const ExtraLeader* e = extraLeader(sc, r)) return e->params.start;
  return sc.followers.at(r - 1).start;
}

const LeaderParams* leaderParams(const Scenario& sc, std::size_t r) {
  if (r == 0) return &sc.leader;
  const ExtraLeader* e = extraLeader(sc, r);
  return e ? &e->params : nullptr;
}

const std::string& navConfigPath(const Scenario& sc, std::size_t r) {
  if (r == 0) return sc.nav_config_path;
  const ExtraLeader* e = extraLeader(sc, r);
  if (!e) throw std::out_of_range("navConfigPath: robot is not a leader");
  return e->nav_config_path;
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
  v.text("localization", localization,
         "its localization: auto, pf, odometry or ground_truth; empty: "
         "[localization] method");
  trajectory.visit(v);
  nav.visit(v);
}

void FollowerParams::visit(params::Visitor& v) {
  v.text("leader", leader,
         "whom it follows: 'leader' or another follower's name");
  v.text("leader2", leader2,
         "the second robot a two-leader law (separation_separation) keeps "
         "its distance to; empty: none");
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
  v.real("separation2_m", separation2_m, "m",
         "desired distance of the control point to leader2",
         params::Range::nonNegative());
  v.choice("controller", controller, formation::controllers().names(),
           "control law");
  v.choice("estimator", estimator, formation::estimators().names(),
           "leader-state estimator");
  static const std::string filters_doc =
      "command filters after the law, in order (registered: " +
      join(formation::commandFilters().names(), ", ") + "); empty: none";
  v.textList("filters", filters, filters_doc.c_str());
  v.choice("pose_source", pose_source, {"estimate", "odometry", "ground_truth"},
           "the follower's own pose for control: its estimate (its "
           "localization: pf, odometry or ground truth, see `localization`), "
           "its raw wheel odometry, or ground truth (metrics always use "
           "ground truth)");
  v.text("localization", localization,
         "its localization: auto, pf, odometry or ground_truth; empty: "
         "[localization] method");
  v.choice("neighbours", neighbours, {"link", "scan"},
           "how its avoidance filters know the other robots: their "
           "broadcasts through a link to each ([link] noise, delay, loss) "
           "or only as points of its own scan");
}

void FormationParams::visit(params::Visitor& v) {
  v.textList("shapes", shapes,
             "named formation shapes, each a section [NAME] with one "
             "'FOLLOWER = separation_m bearing_rad' line per follower");
  v.text("schedule", schedule,
         "shape switches by time, 't_s:shape, t_s:shape' (increasing); "
         "empty: the followers keep their own slots");
  v.real("transition_s", transition_s, "s",
         "slots move smoothly from the old shape to the new over this",
         params::Range::positive());
  v.text("narrow_shape", narrow_shape,
         "the shape taken where the free width ahead (the leader's scan) "
         "drops below narrow_width_m; empty: no switching by event");
  v.real("narrow_width_m", narrow_width_m, "m",
         "free width ahead below which the formation takes narrow_shape",
         params::Range::positive());
  v.real("wide_width_m", wide_width_m, "m",
         "free width ahead above which it goes back (> narrow_width_m: "
         "hysteresis)",
         params::Range::positive());
  v.real("lookahead_m", lookahead_m, "m",
         "how far ahead of the leader's axle the free width is measured",
         params::Range::positive());
  v.textList("path_shapes", path_shapes,
             "shapes whose separations are distances behind the leader along "
             "the path it travelled (bearings unused): a column that follows "
             "the leader through doors and round corners instead of swinging "
             "rigidly in its frame");
  v.real("wide_after_m", wide_after_m, "m",
         "back to the wide shape only once the leader has driven this far "
         "with the free width above wide_width_m, so that the followers "
         "behind it have left the passage; < 0: the narrow shape's longest "
         "separation");
  v.choice("assignment", assignment, {"keep", "optimal"},
           "on a switch: each follower takes its own slot of the new shape "
           "(keep), or the followers of one leader share the new slots out "
           "for the least total travel (optimal, Hungarian algorithm)");
}

void MetricsParams::visit(params::Visitor& v) {
  v.real("settle_threshold_m", settle_threshold_m, "m",
         "settled once the error stays below this to the end",
         params::Range::positive());
  v.real("clearance_rate_hz", clearance_rate_hz, "Hz",
         "rate at which min_clearance_m is sampled (at most the control "
         "rate)",
         params::Range::positive());
  v.real("stuck_error_m", stuck_error_m, "m",
         "a follower counts as stuck while its error stays above this for "
         "longer than stuck_after_s (stuck_time_s in summary.json)",
         params::Range::positive());
  v.real("waypoint_margin_m", waypoint_margin_m, "m",
         "reactive_nav: a waypoint counts as reached by ground truth when the "
         "robot truly came within nav_tolerance_m plus this (the navigator "
         "stops at nav_tolerance_m of its estimate, which is off by its "
         "localization error)",
         params::Range::closed(0.0, 10.0));
  v.real("stuck_after_s", stuck_after_s, "s",
         "how long the error must stay above stuck_error_m to count",
         params::Range::positive());
}

namespace {

/// The sections that are not components': one table, in reference.ini
/// order. The registries' sections go after [faults] (kComponentsAfter).
struct FixedSection {
  const char* name;
  const char* doc;
  void (*visit)(Scenario&, params::Visitor&);
};

const FixedSection kFixedSections[] = {
    {"scenario", "The run: time, seed, dynamics and rates.",
     [](Scenario& s, params::Visitor& v) { s.scenario.visit(v); }},
    {"leader",
     "The leader: start pose and driver (an open-loop trajectory, or\n"
     "MRPT's reactive navigator through waypoints on its odometry and\n"
     "laser: the nav_* keys).",
     [](Scenario& s, params::Visitor& v) { s.leader.visit(v); }},
    {"link",
     "The leader-state broadcast each follower receives from its\n"
     "leader (a follower that others follow broadcasts too): its\n"
     "state at rate_hz, through a link per follower with noise,\n"
     "latency + uniform jitter, independent drops, Gilbert-Elliott\n"
     "burst losses and scheduled blackouts; delivered at the first\n"
     "control tick at or after arrival, in stamp order.",
     [](Scenario& s, params::Visitor& v) { s.link.visit(v); }},
    {"faults",
     "Plant faults: wheel model mismatch (the robot's drive and\n"
     "odometry believe r (1 + e_r), b (1 + e_b)), wheel slip (friction\n"
     "slip_mu in a window, backend = ode) and stalled robots (held in\n"
     "place, commands ignored, in a window). Robot lists: names,\n"
     "'leader', 'all'.",
     [](Scenario& s, params::Visitor& v) { s.faults.visit(v); }},
    {"formation",
     "Formations that change shape: named shapes (a section each, a slot\n"
     "per follower) and a schedule of switches by time; slots move\n"
     "smoothly over transition_s and every switch is logged.",
     [](Scenario& s, params::Visitor& v) { s.formation.visit(v); }},
    {"metrics", "Formation metrics (always on ground truth).",
     [](Scenario& s, params::Visitor& v) { s.metrics.visit(v); }},
    {"clutter",
     "Random clutter: a seeded generator of boxes in a corridor along x,\n"
     "added to the world (one box per equal stretch, against either\n"
     "face, min_gap_m always left free: passable by construction).",
     [](Scenario& s, params::Visitor& v) { s.clutter.visit(v); }},
    {"burger",
     "The TurtleBot3 Burger model (backend = ode; the wheel geometry\n"
     "also drives the kinematic backend's encoders).",
     [](Scenario& s, params::Visitor& v) { s.burger.visit(v); }},
    {"ode",
     "The ODE solver (backend = ode). The physics step is\n"
     "[scenario] physics_dt_s.",
     [](Scenario& s, params::Visitor& v) { s.ode.visit(v); }},
    {"odometry",
     "Wheel odometry of every robot: encoder ticks, the wheel model it\n"
     "integrates with, MRPT motion-model noise per increment (one\n"
     "increment per control tick).",
     [](Scenario& s, params::Visitor& v) { s.odometry.visit(v); }},
    {"imu",
     "The gyro of each robot's IMU (the OpenCR board's), sampled every\n"
     "control tick: the odometry's heading with [odometry] heading = imu\n"
     "(docs/odometry.md). Exact with [odometry] noise_model = none.",
     [](Scenario& s, params::Visitor& v) { s.imu.visit(v); }},
    {"laser",
     "The LDS-01 2-D laser (MRPT grid ray casting; robots see each\n"
     "other unless see_robots = false).",
     [](Scenario& s, params::Visitor& v) { s.laser.visit(v); }},
    {"localization",
     "How each robot knows where it is: MRPT's particle filter on the\n"
     "map with its laser (pf), its odometry, or ground truth; per robot\n"
     "`localization = ...` in its section (docs/localization.md).",
     [](Scenario& s, params::Visitor& v) { s.localization.visit(v); }},
};
constexpr const char* kFollowersAfter = "leader";
constexpr const char* kComponentsAfter = "faults";

/// Every registered component with parameters, once per section, with
/// the docs of the components that use it.
std::vector<std::pair<std::string, std::string>> componentSections() {
  std::vector<std::pair<std::string, std::string>> out;
  const auto add = [&out](const auto& registry, const char* kind) {
    for (const auto& e : registry.entries()) {
      if (e.section.empty()) continue;
      const std::string doc =
          std::string(kind) + " '" + e.name + "': " + e.doc + ".";
      auto it = std::find_if(out.begin(), out.end(), [&](const auto& p) {
        return p.first == e.section;
      });
      if (it == out.end())
        out.emplace_back(e.section, doc);
      else
        it->second += "\n" + doc;
    }
  };
  add(formation::controllers(), "Controller");
  add(formation::commandFilters(), "Command filter");
  add(formation::estimators(), "Estimator");
  return out;
}

}  // namespace

std::vector<std::string> scenarioSections() {
  std::vector<std::string> names;
  for (const FixedSection& f : kFixedSections) {
    names.push_back(f.name);
    if (std::string(f.name) == kComponentsAfter)
      for (const auto& c : componentSections()) names.push_back(c.first);
  }
  return names;
}

using config::lower;

const char* const kRobotNameRule =
    "a robot name of 1 to 32 characters: a letter, then letters, digits, "
    "'_' or '-'";
const char* const kScenarioNameRule =
    "a scenario name of at most 256 bytes of UTF-8 text without control "
    "characters";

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
  if (name.size() > 256) return false;
  // UTF-8 without control characters (it reaches JSON, CSV and consoles).
  for (std::size_t i = 0; i < name.size();) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (c < 0x20 || c == 0x7f) return false;
    std::size_t len = c < 0x80         ? 1
                      : (c >> 5) == 6  ? 2
                      : (c >> 4) == 14 ? 3
                      : (c >> 3) == 30 ? 4
                                       : 0;
    if (len == 0 || i + len > name.size()) return false;
    for (std::size_t k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(name[i + k]) >> 6) != 2) return false;
    if (len == 2 && c < 0xc2) return false;  // overlong
    i += len;
  }
  return true;
}

namespace {
/// Checks and completes a leader section's driver ([leader] or an extra
/// leader's): the path parsed, the navigator's waypoints, rate, laser and
/// config resolved into nav_config_path.
void loadLeaderDriver(const config::IniDocument& doc,
                      const std::string& section,
                      const sensors::LaserParams& laser,
                      const ScenarioParams& scenario, LeaderParams& leader,
                      std::string& nav_config_path) {
  if (leader.trajectory.driver == nav::kPathDriver) {
    try {
      leader.trajectory.segments = nav::parsePath(leader.trajectory.path);
    } catch (const std::invalid_argument& e) {
      throw InputError(
          doc.originOf(section, "path"), section, "path",
          leader.trajectory.path,
          std::string("a path for driver = path (") + e.what() + ")");
    }
  }
  if (leader.trajectory.driver != nav::kReactiveNavDriver) return;
  const auto& wp = leader.nav.waypoints_m;
  if (wp.empty() || wp.size() % 2 != 0)
    throw InputError(doc.originOf(section, "nav_waypoints_m"), section,
                     "nav_waypoints_m", std::to_string(wp.size()) + " numbers",
                     "x y pairs in W (at least one waypoint) for driver = "
                     "reactive_nav");
  if (leader.nav.rate_hz > scenario.control_rate_hz)
    throw InputError(doc.originOf(section, "nav_rate_hz"), section,
                     "nav_rate_hz", config::formatReal(leader.nav.rate_hz),
                     "at most [scenario] control_rate_hz = " +
                         config::formatReal(scenario.control_rate_hz));
  if (!namesRobot(laser.carriers, config::lower(section)))
    throw InputError(doc.originOf("laser", "carriers"), "laser", "carriers",
                     join(laser.carriers, " "),
                     "'" + section +
                         "' among the carriers: the reactive_nav driver "
                         "senses obstacles with its laser");
  if (leader.nav.config.empty()) {
    nav_config_path = nav::defaultNavConfigPath();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(nav_config_path, ec))
      throw InputError(
          doc.originOf(section, "nav_config"), section, "nav_config", "",
          "a navigator config: the shipped "
          "reactive_nav_burger.ini was not found (looked in " +
              shareDirSearched() + "; set FORMSIM_SHARE_DIR or nav_config)");
  } else {
    std::filesystem::path c(leader.nav.config);
    if (c.is_relative())
      c = std::filesystem::path(doc.source()).parent_path() / c;
    nav_config_path = c.lexically_normal().string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(nav_config_path, ec))
      throw InputError(doc.originOf(section, "nav_config"), section,
                       "nav_config", leader.nav.config,
                       "an existing MRPT reactive-navigation .ini (looked "
                       "for " +
                           nav_config_path + ")");
  }
}
}  // namespace

namespace {
void checkLocalization(const Scenario& sc, config::IniDocument& doc);
}  // namespace

Scenario loadScenario(config::IniDocument& doc,
                      const std::vector<std::string>& other_sections,
                      const std::vector<std::string>& dropped_followers) {
  Scenario sc;
  sc.source = doc.source();
  for (const FixedSection& f : kFixedSections) {
    doc.markKnown(f.name);
    config::IniLoader loader(doc, f.name);
    f.visit(sc, loader);
  }
  for (const std::string& section : sc.components.sections())
    config::load(doc, section, sc.components.at(section));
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
    // Not beside the config: the shipped config dir's view, so a shipped
    // config copied elsewhere still finds ../worlds/x.ini (core/share.h).
    std::string shared;
    if (!std::filesystem::is_regular_file(sc.world_path, ec) &&
        std::filesystem::path(sc.scenario.world).is_relative() &&
        !shareDir().empty()) {
      shared =
          (std::filesystem::path(shareDir()) / "config" / sc.scenario.world)
              .lexically_normal()
              .string();
      if (std::filesystem::is_regular_file(shared, ec)) sc.world_path = shared;
    }
    if (!std::filesystem::is_regular_file(sc.world_path, ec))
      throw InputError(
          doc.originOf("scenario", "world"), "scenario", "world",
          sc.scenario.world,
          "an existing world .ini file (looked for " + sc.world_path +
              (shared.empty() ? std::string()
                              : " and, for shipped worlds, " + shared) +
              ")");
  }
  if (sc.clutter.boxes > 0) {
    const ClutterParams& c = sc.clutter;
    const auto bad = [&doc](const char* key, double value,
                            const std::string& expected) {
      throw InputError(doc.originOf("clutter", key), "clutter", key,
                       config::formatReal(value), expected);
    };
    if (sc.world_path.empty())
      throw InputError(doc.originOf("clutter", "boxes"), "clutter", "boxes",
                       std::to_string(c.boxes),
                       "0 without a world ([scenario] world): the boxes are "
                       "added to the world's grid");
    if (!(c.x_max_m > c.x_min_m))
      bad("x_max_m", c.x_max_m, "more than x_min_m");
    if (!(c.y_max_m > c.y_min_m))
      bad("y_max_m", c.y_max_m, "more than y_min_m");
    if (c.length_max_m < c.length_min_m)
      bad("length_max_m", c.length_max_m, "at least length_min_m");
    if (c.depth_min_m + c.min_gap_m > c.y_max_m - c.y_min_m)
      bad("min_gap_m", c.min_gap_m,
          "at most the corridor's width (y_max_m - y_min_m) less depth_min_m");
  }
  loadLeaderDriver(doc, kLeaderName, sc.laser, sc.scenario, sc.leader,
                   sc.nav_config_path);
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
  std::set<std::string> reserved;
  for (const auto& s : scenarioSections()) reserved.insert(lower(s));
  for (const auto& s : other_sections) reserved.insert(lower(s));
  // Robots: a documented cap (each is a body, a controller, an estimator
  // and a log; a list past it is a mistake, not a study).
  const std::size_t robots =
      1 + sc.scenario.followers.size() + sc.scenario.extra_leaders.size();
  if (robots > kMaxRobots)
    fail("scenario",
         sc.scenario.followers.size() >= sc.scenario.extra_leaders.size()
             ? "followers"
             : "extra_leaders",
         std::to_string(robots) + " robots",
         "at most " + std::to_string(kMaxRobots) +
             " robots in a run (the leader, followers and extra leaders)");
  std::set<std::string> names;
  for (const auto& name : sc.scenario.followers) {
    if (!isValidRobotName(name))
      fail("scenario", "followers", name, kRobotNameRule);
    const std::string l = lower(name);
    if (reserved.count(l) || l == kLeaderName)
      fail("scenario", "followers", name,
           "a follower name that is not 'leader' nor a section name (" +
               join(reserved, ", ") + ")");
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
  // Followers an override dropped: their sections are still read and
  // checked (a typo in them is still an error), they do not run, and a
  // reference to them is ignored where it only equips or disturbs them
  // (carriers, faults, shape slots) and an error where a running robot
  // would depend on them (leader, leader2).
  std::set<std::string> dropped;
  for (const auto& name : dropped_followers) {
    const std::string l = lower(name);
    if (names.count(l) || !dropped.insert(l).second) continue;
    if (!doc.hasSection(name))
      fail(name, "", "",
           "a section [" + name + "] for follower '" + name +
               "' listed in the file's [scenario] followers");
    FollowerParams f;
    f.name = name;
    config::load(doc, name, f);
    checkFollowerBounds(doc, f);
    sc.dropped_followers.push_back(name);
  }
  // Extra leaders: robots of their own, each driven by a section with
  // [leader]'s keys.
  std::set<std::string> heads;
  for (const auto& name : sc.scenario.extra_leaders) {
    if (!isValidRobotName(name))
      fail("scenario", "extra_leaders", name, kRobotNameRule);
    const std::string l = lower(name);
    if (reserved.count(l) || l == kLeaderName || names.count(l) ||
        dropped.count(l))
      fail("scenario", "extra_leaders", name,
           "a leader name that is not 'leader', a follower's nor a section "
           "name");
    if (!heads.insert(l).second)
      fail("scenario", "extra_leaders", name, "unique leader names");
    if (!doc.hasSection(name))
      fail(name, "", "",
           "a section [" + name + "] for leader '" + name +
               "' listed in [scenario] extra_leaders ([leader]'s keys)");
    ExtraLeader e;
    e.name = name;
    config::load(doc, name, e.params);
    loadLeaderDriver(doc, name, sc.laser, sc.scenario, e.params,
                     e.nav_config_path);
    sc.extra_leaders.push_back(std::move(e));
  }
  // Any robot that runs, by its lower-case name.
  const auto isRobot = [&](const std::string& l) {
    return l == kLeaderName || names.count(l) || heads.count(l);
  };
  const std::string robot_names =
      heads.empty() ? "'leader' or a name listed in [scenario] followers"
                    : "'leader', a name listed in [scenario] followers or "
                      "extra_leaders";
  const auto droppedError = [&](const std::string& who) {
    return "a robot that runs: '" + who +
           "' is in the file's [scenario] followers but not in followers "
           "= " +
           join(sc.scenario.followers, " ") + " (" +
           doc.originOf("scenario", "followers") +
           "), so it is not simulated; drop the followers that follow it "
           "too, or follow another robot";
  };
  // Formation shapes: sections of their own, one slot per follower named.
  for (const auto& shape : sc.formation.shapes) {
    const std::string ls = lower(shape);
    if (!isValidRobotName(shape))
      fail("formation", "shapes", shape,
           "a shape name of 1 to 32 characters: a letter, then letters, "
           "digits, '_' or '-'");
    if (reserved.count(ls) || isRobot(ls))
      fail("formation", "shapes", shape,
           "a shape name that is not a robot's nor a section's");
    for (const auto& other : sc.shapes)
      if (lower(other.name) == ls)
        fail("formation", "shapes", shape, "unique shape names");
    if (!doc.hasSection(shape))
      fail(shape, "", "",
           "a section [" + shape + "] for shape '" + shape +
               "' listed in [formation] shapes");
    doc.markKnown(shape);
    Shape sh;
    sh.name = shape;
    sh.slots.resize(sc.followers.size());
    for (const auto& key : doc.keys(shape)) {
      const auto value = doc.take(shape, key);
      std::size_t fi = sc.followers.size();
      for (std::size_t i = 0; i < sc.followers.size(); ++i)
        if (lower(sc.followers[i].name) == lower(key)) fi = i;
      if (fi == sc.followers.size() && dropped.count(lower(key)))
        continue;  // a dropped follower's slot
      if (fi == sc.followers.size())
        fail(shape, key, value.value_or(""),
             "a follower listed in [scenario] followers");
      std::istringstream is(value.value_or(""));
      std::string a, b, extra;
      double sep = 0.0, bearing = 0.0;
      if (!(is >> a >> b) || (is >> extra) || !config::parseReal(a, sep) ||
          !config::parseReal(b, bearing) || !(sep >= 0.0) ||
          !(std::abs(bearing) <= 100.0))
        fail(shape, key, value.value_or(""),
             "'separation_m bearing_rad': two numbers, separation >= 0");
      formation::Slot slot = sc.followers[fi].slot;
      slot.separation_m = sep;
      slot.bearing_rad = bearing;
      sh.slots[fi] = slot;
    }
    sc.shapes.push_back(sh);
  }
  for (const auto& name : sc.formation.path_shapes) {
    bool found = false;
    for (Shape& sh : sc.shapes)
      if (lower(sh.name) == lower(name)) {
        sh.along_path = found = true;
        for (std::size_t i = 0; i < sh.slots.size(); ++i)
          if (auto& slot = sh.slots[i]) {
            if (!(slot->separation_m > 0.0))
              fail(sh.name, sc.followers[i].name,
                   config::formatReal(slot->separation_m),
                   "separations > 0 in a shape of [formation] path_shapes "
                   "(a distance behind the leader along its path)");
            slot->along_path = true;
          }
      }
    if (!found)
      fail("formation", "path_shapes", name,
           "shapes listed in [formation] shapes");
  }
  {
    std::istringstream is(sc.formation.schedule);
    std::string tok;
    while (std::getline(is, tok, ',')) {
      tok = config::trim(tok);
      if (tok.empty()) continue;
      const auto colon = tok.find(':');
      ShapeSwitch sw;
      const std::string name =
          colon == std::string::npos ? "" : config::trim(tok.substr(colon + 1));
      bool found = false;
      for (std::size_t k = 0; k < sc.shapes.size(); ++k)
        if (lower(sc.shapes[k].name) == lower(name)) {
          sw.shape = k;
          found = true;
        }
      if (colon == std::string::npos ||
          !config::parseReal(config::trim(tok.substr(0, colon)), sw.t_s) ||
          !(sw.t_s >= 0.0) || !found ||
          (!sc.schedule.empty() && !(sw.t_s > sc.schedule.back().t_s)))
        fail("formation", "schedule", sc.formation.schedule,
             "'t_s:shape, t_s:shape' with increasing times >= 0 and shapes "
             "listed in [formation] shapes ('" +
                 tok + "' is not)");
      sc.schedule.push_back(sw);
    }
  }
  if (!sc.formation.narrow_shape.empty()) {
    for (std::size_t k = 0; k < sc.shapes.size(); ++k)
      if (lower(sc.shapes[k].name) == lower(sc.formation.narrow_shape))
        sc.narrow_shape = k;
    if (!sc.narrow_shape)
      fail("formation", "narrow_shape", sc.formation.narrow_shape,
           "a shape listed in [formation] shapes");
    if (!(sc.formation.wide_width_m > sc.formation.narrow_width_m))
      fail("formation", "wide_width_m",
           config::formatReal(sc.formation.wide_width_m),
           "more than narrow_width_m = " +
               config::formatReal(sc.formation.narrow_width_m) +
               " (the hysteresis band)");
    if (!namesRobot(sc.laser.carriers, kLeaderName))
      fail("laser", "carriers", "",
           "the leader among the carriers: [formation] narrow_shape "
           "measures the free width ahead with its laser");
  }
  // Laser carriers name robots.
  for (const auto& c : sc.laser.carriers) {
    const std::string l = lower(c);
    if (l != "all" && !isRobot(l) && !dropped.count(l))
      fail("laser", "carriers", c, "'all', " + robot_names);
  }
  // Each follower's leader(s) resolve, without cycles; the law gets the
  // number of leaders it follows; the filters are registered ones.
  std::map<std::string, std::vector<std::string>> parents;
  for (const auto& f : sc.followers) {
    const std::string ll = lower(f.leader);
    if (dropped.count(ll))
      fail(f.name, "leader", f.leader, droppedError(f.leader));
    if (!isRobot(ll))
      fail(f.name, "leader", f.leader,
           heads.empty() ? "'leader' or the name of another follower"
                         : "'leader', an extra leader or the name of another "
                           "follower");
    if (ll == lower(f.name)) fail(f.name, "leader", f.leader, "not itself");
    parents[lower(f.name)].push_back(ll);
    const auto* law = formation::controllers().find(f.controller);
    if (law->leaders == 2) {
      const std::string l2 = lower(f.leader2);
      if (dropped.count(l2))
        fail(f.name, "leader2", f.leader2, droppedError(f.leader2));
      if (l2.empty() || !isRobot(l2))
        fail(f.name, "leader2", f.leader2,
             "'leader', an extra leader or another follower's name: "
             "controller = " +
                 f.controller + " keeps distances to two robots");
      if (l2 == lower(f.name)) fail(f.name, "leader2", f.leader2, "not itself");
      if (l2 == ll)
        fail(f.name, "leader2", f.leader2,
             "a robot other than its leader '" + f.leader + "'");
      if (!(f.separation2_m > 0.0))
        fail(f.name, "separation2_m", config::formatReal(f.separation2_m),
             "a distance > 0 to leader2 for controller = " + f.controller);
      parents[lower(f.name)].push_back(l2);
    } else if (!f.leader2.empty()) {
      fail(f.name, "leader2", f.leader2,
           "no second leader: it has no effect with controller = " +
               f.controller +
               " (only two-leader laws such as "
               "separation_separation use it)");
    }
    for (const auto& filter : f.filters) {
      const auto* c = formation::commandFilters().find(filter);
      if (!c)
        fail(f.name, "filters", filter,
             "registered command filters (" +
                 join(formation::commandFilters().names(), ", ") + ")");
      if (c->perceives && !namesRobot(sc.laser.carriers, lower(f.name)))
        fail("laser", "carriers", join(sc.laser.carriers, " "),
             "'" + f.name + "' among the carriers: its filter " + filter +
                 " avoids what its own laser sees");
    }
  }
  // Leaders before followers: a follower is placed once all the robots it
  // follows are; what cannot be placed is on a cycle.
  {
    std::set<std::string> placed = heads;
    placed.insert(kLeaderName);
    for (bool progress = true; progress;) {
      progress = false;
      for (const auto& f : sc.followers) {
        const std::string n = lower(f.name);
        if (placed.count(n)) continue;
        bool ready = true;
        for (const auto& p : parents[n]) ready = ready && placed.count(p);
        if (ready) progress = placed.insert(n).second || progress;
      }
    }
    for (const auto& f : sc.followers)
      if (!placed.count(lower(f.name)))
        fail(f.name, "leader", f.leader,
             heads.empty() ? "a chain that ends at 'leader' (found a cycle)"
                           : "a chain that ends at a leader (found a cycle)");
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
      if (l != "all" && !isRobot(l) && !dropped.count(l))
        fail("faults", key, c, "'all', " + robot_names);
    }
  };
  checkRobots("mismatch_robots", sc.faults.mismatch_robots);
  checkRobots("slip_robots", sc.faults.slip_robots);
  checkRobots("stall_robots", sc.faults.stall_robots);
  if (!sc.faults.slip_robots.empty() && sc.scenario.backend != "ode") {
    fail("faults", "slip_robots", join(sc.faults.slip_robots, " "),
         "an empty list: wheel slip needs friction, which the " +
             sc.scenario.backend +
             " backend does not model ([scenario] backend = ode has it)");
  }
  checkScenarioSafety(sc, doc);
  if (!sc.world_path.empty()) {
    sc.world = std::make_shared<const world::OccupancyWorld>(
        world::OccupancyWorld::load(sc.world_path));
    checkScenarioWorld(sc, *sc.world, doc);
  }
  checkLocalization(sc, doc);
  return sc;
}

namespace {
/// Robot r's section and its `localization` value.
std::pair<std::string, const std::string*> localizationKey(const Scenario& sc,
                                                           std::size_t r) {
  if (r == 0) return {kLeaderName, &sc.leader.localization};
  if (r <= sc.followers.size())
    return {sc.followers[r - 1].name, &sc.followers[r - 1].localization};
  const ExtraLeader& e = sc.extra_leaders[r - 1 - sc.followers.size()];
  return {e.name, &e.params.localization};
}

bool hasWalls(const world::OccupancyWorld* w) {
  return w && w->occupiedCellCount() > 0;
}
}  // namespace

localization::Method localizationOf(const Scenario& sc, std::size_t r,
                                    const world::OccupancyWorld* world) {
  const std::string& own = *localizationKey(sc, r).second;
  const std::string m = lower(own.empty() ? sc.localization.method : own);
  if (m == "pf") return localization::Method::pf;
  if (m == "ground_truth") return localization::Method::ground_truth;
  if (m == "odometry") return localization::Method::odometry;
  const bool laser = namesRobot(sc.laser.carriers, lower(robotName(sc, r)));
  return laser && hasWalls(world) ? localization::Method::pf
                                  : localization::Method::odometry;
}

namespace {
/// [localization] and every robot's `localization`: known methods; pf only
/// for a robot with a laser in a world with walls; particle bounds ordered.
void checkLocalization(const Scenario& sc, config::IniDocument& doc) {
  const auto& p = sc.localization;
  if (p.min_particles > p.max_particles)
    throw InputError(
        doc.originOf("localization", "min_particles"), "localization",
        "min_particles", std::to_string(p.min_particles),
        "at most max_particles = " + std::to_string(p.max_particles));
  for (std::size_t r = 0; r < robotCount(sc); ++r) {
    const auto [section, own] = localizationKey(sc, r);
    const bool mine = !own->empty();
    const std::string where = mine ? section : "localization";
    const std::string key = mine ? "localization" : "method";
    const std::string value = mine ? *own : p.method;
    const std::string m = lower(value);
    if (m != "auto" && m != "pf" && m != "odometry" && m != "ground_truth")
      throw InputError(doc.originOf(where, key), where, key, value,
                       "auto, pf, odometry or ground_truth");
    if (m != "pf") continue;
    const std::string robot = robotName(sc, r);
    if (!namesRobot(sc.laser.carriers, lower(robot)))
      throw InputError(doc.originOf(where, key), where, key, value,
                       "not pf for robot '" + robot +
                           "': it carries no laser ([laser] carriers)");
    if (sc.world_path.empty() || (sc.world && !hasWalls(sc.world.get())))
      throw InputError(doc.originOf(where, key), where, key, value,
                       "not pf for robot '" + robot +
                           "': the world has no map to localize on "
                           "([scenario] world)");
  }
}
}  // namespace

void writeScenarioReference(config::IniWriter& w) {
  Scenario sc;
  for (const FixedSection& f : kFixedSections) {
    w.section(f.name, f.doc);
    f.visit(sc, w);
    if (std::string(f.name) == kFollowersAfter) {
      FollowerParams fp;
      fp.name = sc.scenario.followers.front();
      w.section(fp.name,
                "One section per name in [scenario] followers: start pose, "
                "its\nleader(s), its slot, control law, estimator and "
                "command filters.");
      fp.visit(w);
    }
    if (std::string(f.name) == kComponentsAfter)
      for (const auto& [section, doc] : componentSections()) {
        w.section(section, doc);
        sc.components.at(section).visit(w);
      }
  }
}

}  // namespace formsim::sim
