// formsim viz: what the 3-D view shows at one instant, whoever produced it
// (a live simulation, formsim-replay reading a finished run's files).
//
// All coordinates are in the world frame W [m, rad]; robots are indexed
// as in the simulation (0 = the leader, then the followers in [scenario]
// followers order).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "formsim/core/pose.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::viz {

/// One follower at one instant.
struct FollowerView {
  std::size_t robot = 0;   ///< its robot index
  std::size_t leader = 0;  ///< the robot it follows
  Point2 slot_W;           ///< its slot's desired point (ground truth)
  Point2 control_W;        ///< its control point (offset ahead of the axle)
  double error_m = 0.0;    ///< |control point - slot| (ground truth)
  /// Its estimate of its leader's pose (valid: it has one).
  bool estimate_valid = false;
  Pose2 estimate_W;
  /// The link from its leader, when known (live runs; a run's files do not
  /// record it): age of the newest message received [s] (+inf: none yet)
  /// and whether a message was lost since the previous frame.
  bool link_known = false;
  double link_age_s = std::numeric_limits<double>::infinity();
  bool link_lost_now = false;
  std::size_t link_sent = 0, link_lost = 0;
};

/// The newest scan of one laser carrier: its hits in W.
struct ScanView {
  std::size_t robot = 0;
  double t_s = 0.0;  ///< when it was taken
  Pose2 sensor_W;
  std::vector<Point2> hits_W;
};

/// Everything drawn at one instant.
struct Frame {
  double t_s = 0.0;
  std::vector<Pose2> poses;  ///< every robot, ground truth
  /// Every robot's estimate of its own pose (its localization); empty when
  /// not known.
  std::vector<Pose2> estimates;
  std::vector<FollowerView> followers;
  std::vector<ScanView> scans;  ///< newest per carrier
};

/// What does not change over a run.
struct SceneInfo {
  std::vector<std::string> names;                              ///< per robot
  double length_m = 0.138, width_m = 0.178, height_m = 0.192;  ///< Burger
  double chassis_x_m = -0.032;   ///< footprint centre ahead of the axle
  double scan_height_m = 0.172;  ///< laser height above ground
  /// A message older than this counts as late [s] (two broadcast periods).
  double link_late_s = 0.1;
  const world::OccupancyWorld* world = nullptr;  ///< null: an endless floor
};

/// Each robot's recent path, for the trails: points at least min_step_m
/// apart, the newest kept_s seconds.
class Trails {
 public:
  explicit Trails(double kept_s = 60.0, double min_step_m = 0.01)
      : kept_s_(kept_s), min_step_m_(min_step_m) {}
  void clear() { paths_.clear(); }
  void add(double t_s, const std::vector<Pose2>& poses);
  /// Per robot, oldest first.
  const std::vector<std::vector<Point2>>& paths() const { return paths_; }

 private:
  double kept_s_, min_step_m_;
  std::vector<std::vector<Point2>> paths_;
  std::vector<std::vector<double>> times_;
};

}  // namespace formsim::viz
