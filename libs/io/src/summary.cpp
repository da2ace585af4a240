#include "formsim/io/summary.h"

#include "formsim/world/world.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "formsim/core/files.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/nav/trajectory.h"

namespace formsim::io {

namespace {
nlohmann::ordered_json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v)
                          : nlohmann::ordered_json();
}
double numberOr(const nlohmann::json& j, double if_null) {
  return j.is_null() ? if_null : j.get<double>();
}
/// A leader's figures (the "leader" object and each extra leader's).
nlohmann::ordered_json leaderJson(const sim::LeaderResult& l) {
  using nlohmann::ordered_json;
  ordered_json lead;
  lead["driver"] = l.driver;
  lead["path_length_m"] = l.path_length_m;
  lead["waypoints_reached"] = l.waypoints_reached;
  lead["waypoints_total"] = l.waypoints_total;
  if (l.driver == nav::kReactiveNavDriver) {
    lead["waypoints_reached_truth"] = l.waypoints_reached_truth;
    ordered_json closest = ordered_json::array();
    for (double d : l.waypoint_closest_m) closest.push_back(finiteOrNull(d));
    lead["waypoint_closest_m"] = closest;
  }
  lead["collisions"] = l.collisions;
  if (l.driver == nav::kReactiveNavDriver) {
    lead["navigation_finished"] = l.navigation_finished;
    lead["navigation_failed"] = l.navigation_failed;
    lead["navigation_failure"] = l.navigation_failure.empty()
                                     ? ordered_json()
                                     : ordered_json(l.navigation_failure);
    lead["waypoints_skipped"] = l.waypoints_skipped;
    lead["navigation_finished_at_s"] =
        l.navigation_finished_at_s ? ordered_json(*l.navigation_finished_at_s)
                                   : ordered_json();
    // Every event type with its count (zeros included: a reader need not
    // know which ones can happen).
    ordered_json ev;
    for (int t = 0;
         t <= static_cast<int>(nav::NavEvent::Type::navigation_error); ++t) {
      const auto type = static_cast<nav::NavEvent::Type>(t);
      ev[nav::toString(type)] = nav::countEvents(l.events, type);
    }
    lead["events"] = ev;
  }
  return lead;
}

}  // namespace

nlohmann::ordered_json followerToJson(const sim::FollowerResult& f) {
  nlohmann::ordered_json o;
  o["name"] = f.name;
  o["leader"] = f.leader;
  o["controller"] = f.controller;
  o["estimator"] = f.estimator;
  o["settle_threshold_m"] = f.settle_threshold_m;
  o["settle_time_s"] = f.settle_time_s
                           ? nlohmann::ordered_json(*f.settle_time_s)
                           : nlohmann::ordered_json();
  o["rms_error_m"] = f.rms_error_m;
  o["steady_rms_error_m"] = finiteOrNull(f.steady_rms_error_m);
  o["max_error_m"] = f.max_error_m;
  o["final_error_m"] = f.final_error_m;
  o["rms_heading_error_rad"] = f.rms_heading_error_rad;
  o["steady_rms_heading_error_rad"] =
      finiteOrNull(f.steady_rms_heading_error_rad);
  o["min_clearance_m"] = finiteOrNull(f.min_clearance_m);
  o["min_wall_clearance_m"] = finiteOrNull(f.min_wall_clearance_m);
  o["min_robot_clearance_m"] = finiteOrNull(f.min_robot_clearance_m);
  o["collisions"] = f.collisions;
  o["stuck_time_s"] = f.stuck_time_s;
  o["deadlocks"] = f.deadlocks;
  o["deadlock_time_s"] = f.deadlock_time_s;
  return o;
}

sim::FollowerResult followerFromJson(const nlohmann::json& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  sim::FollowerResult f;
  f.name = o.at("name").get<std::string>();
  f.leader = o.at("leader").get<std::string>();
  f.controller = o.at("controller").get<std::string>();
  f.estimator = o.at("estimator").get<std::string>();
  f.settle_threshold_m = o.at("settle_threshold_m").get<double>();
  if (!o.at("settle_time_s").is_null())
    f.settle_time_s = o.at("settle_time_s").get<double>();
  f.rms_error_m = o.at("rms_error_m").get<double>();
  f.steady_rms_error_m = numberOr(o.at("steady_rms_error_m"), nan);
  f.max_error_m = o.at("max_error_m").get<double>();
  f.final_error_m = o.at("final_error_m").get<double>();
  f.rms_heading_error_rad = o.at("rms_heading_error_rad").get<double>();
  f.steady_rms_heading_error_rad =
      numberOr(o.at("steady_rms_heading_error_rad"), nan);
  const double inf = std::numeric_limits<double>::infinity();
  f.min_clearance_m = numberOr(o.at("min_clearance_m"), inf);
  f.min_wall_clearance_m = numberOr(o.at("min_wall_clearance_m"), inf);
  f.min_robot_clearance_m = numberOr(o.at("min_robot_clearance_m"), inf);
  f.collisions = o.at("collisions").get<std::size_t>();
  f.stuck_time_s = o.at("stuck_time_s").get<double>();
  f.deadlocks = o.at("deadlocks").get<std::size_t>();
  f.deadlock_time_s = o.at("deadlock_time_s").get<double>();
  return f;
}

nlohmann::ordered_json worldToJson(const world::OccupancyWorld& w,
                                   const std::string& path) {
  nlohmann::ordered_json o;
  const world::Box b = w.bounds();
  const std::size_t cells = w.cellsX() * w.cellsY();
  const std::size_t unknown = w.unknownCellCount();
  const std::size_t known_occupied =
      w.occupiedCellCount() - (w.unknownOccupied() ? unknown : 0);
  o["file"] = path;
  o["bounds_m"] = {{"x_min", b.x_min},
                   {"x_max", b.x_max},
                   {"y_min", b.y_min},
                   {"y_max", b.y_max}};
  o["resolution_m"] = w.resolution();
  o["cells_x"] = w.cellsX();
  o["cells_y"] = w.cellsY();
  o["cells"] = cells;
  o["occupied_cells"] = known_occupied;
  o["unknown_cells"] = unknown;
  o["free_cells"] = cells - known_occupied - unknown;
  o["unknown_as"] = w.unknownOccupied() ? "occupied" : "free";
  o["wall_cells"] = w.occupiedCellCount();
  o["wall_boxes"] = w.cellBoxCount();
  o["border_walls"] = w.borderWalls();
  o["wall_height_m"] = w.wallHeight();
  return o;
}

void writeSummary(const std::string& path, const sim::Scenario& sc,
                  const sim::Result& r,
                  const std::vector<CheckOutcome>& checks) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["config"] = sc.source;
  j["scenario"] = sc.scenario.name;
  j["seed"] = sc.scenario.seed;
  j["backend"] = sc.scenario.backend;
  j["sim_time_s"] = r.sim_time_s;
  j["interrupted"] = r.interrupted;
  j["stopped"] = r.stopped.empty() ? ordered_json() : ordered_json(r.stopped);
  j["wall_time_s"] = r.wall_time_s;
  j["real_time_factor"] = r.real_time_factor;
  j["control_rate_hz"] = sc.scenario.control_rate_hz;
  j["ticks"] = r.ticks;
  j["collisions"] = r.collisions;
  j["collisions_modelled"] = r.collisions_modelled;
  ordered_json fol = ordered_json::array();
  for (const auto& f : r.followers) fol.push_back(followerToJson(f));
  j["followers"] = fol;
  ordered_json dl = ordered_json::array();
  for (const auto& d : r.deadlocks) {
    ordered_json e;
    e["t_s"] = d.t_s;
    e["blocked_since_s"] = d.blocked_since_s;
    e["follower"] = d.follower;
    e["filter"] = d.filter;
    e["duration_s"] =
        d.duration_s < 0.0 ? ordered_json() : ordered_json(d.duration_s);
    e["x_m"] = d.pose.x;
    e["y_m"] = d.pose.y;
    e["error_m"] = d.error_m;
    dl.push_back(e);
  }
  j["deadlocks"] = dl;
  j["leader"] = leaderJson(r.leader);
  ordered_json loc = ordered_json::array();
  for (const auto& l : r.localization) {
    ordered_json o;
    o["robot"] = l.robot;
    o["method"] = l.method;
    o["localization_rms_m"] = l.rms_m;
    o["localization_max_m"] = l.max_m;
    o["localization_final_m"] = l.final_m;
    o["heading_rms_rad"] = l.rms_heading_rad;
    o["heading_max_rad"] = l.max_heading_rad;
    o["lost"] = l.lost;
    o["lost_time_s"] = l.lost_time_s;
    o["lost_at_end"] = l.lost_at_end;
    if (l.method == "pf") {
      o["updates"] = l.updates;
      o["mean_particles"] = l.mean_particles;
      o["max_particles"] = l.max_particles;
      o["final_spread_m"] = l.final_spread_m;
    }
    loc.push_back(o);
  }
  j["localization"] = loc;
  ordered_json lev = ordered_json::array();
  for (const auto& e : r.localization_events) {
    ordered_json o;
    o["t_s"] = e.t_s;
    o["robot"] = e.robot;
    o["event"] = e.lost ? "lost" : "recovered";
    o["error_m"] = e.error_m;
    o["spread_m"] = e.spread_m;
    lev.push_back(o);
  }
  j["localization_events"] = lev;
  if (!r.extra_leaders.empty()) {
    ordered_json extra = ordered_json::array();
    for (const auto& l : r.extra_leaders) {
      ordered_json e;
      e["name"] = l.name;
      e.update(leaderJson(l));
      extra.push_back(e);
    }
    j["extra_leaders"] = extra;
  }
  j["world"] =
      sc.world ? worldToJson(*sc.world, sc.world_path) : ordered_json();
  ordered_json chk;
  bool passed = true;
  ordered_json failed = ordered_json::array(), all = ordered_json::array();
  for (const auto& c : checks) {
    passed = passed && c.passed;
    ordered_json o;
    o["name"] = c.name;
    o["passed"] = c.passed;
    o["reason"] = c.reason;
    if (!c.passed) failed.push_back(o);
    all.push_back(o);
  }
  chk["passed"] = passed;
  chk["failed"] = failed;
  chk["evaluated"] = all;
  j["checks"] = chk;
  writeFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace formsim::io
