// formsim sim (internal): what every robot believes its pose is.
//
// Per robot its localization method (scenario.h, localizationOf()): a
// particle filter on the map with its own scans and odometry, its odometry
// alone, or ground truth. Run only for the robots whose estimate something
// uses (tracked). Each tick it compares each estimate with ground truth:
// the error statistics and the lost / recovered events.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "formsim/localization/particle_filter.h"
#include "formsim/physics/backend.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"
#include "sensing.h"

namespace formsim::sim::detail {

class Localizers {
 public:
  Localizers(const Scenario& sc, const world::OccupancyWorld* world,
             std::uint64_t seed, double control_dt_s);
  ~Localizers();

  localization::Method method(std::size_t r) const { return method_[r]; }
  /// Robot r's estimate is used: it is computed from now on.
  void track(std::size_t r) { tracked_[r] = 1; }
  bool tracked(std::size_t r) const { return tracked_[r] != 0; }
  /// Some tracked robot runs a particle filter (it needs its scans).
  bool filtering() const;
  /// Whether robot r's estimate needs its odometry.
  bool needsOdometry(std::size_t r) const {
    return tracked(r) && method_[r] != localization::Method::ground_truth;
  }

  /// This tick's estimates: the filters take the scans of `lasers` if
  /// `scanned`, then every tracked robot's estimate is set and compared
  /// with ground truth.
  void update(double t_s, const std::vector<Pose2>& odometry,
              const Lasers& lasers, bool scanned,
              const physics::GroundTruth& truth);

  /// Every robot's estimate (an untracked robot's stays its start pose).
  const std::vector<Pose2>& estimates() const { return belief_; }
  std::vector<LocalizationResult> results() const;
  const std::vector<LocalizationEvent>& events() const { return events_; }

 private:
  struct Robot;
  const Scenario& sc_;
  std::vector<localization::Method> method_;
  std::vector<char> tracked_;
  std::vector<Pose2> belief_;
  std::vector<Robot> robots_;
  std::vector<LocalizationEvent> events_;
  double dt_;
  sensors::LaserScan masked_;  ///< scratch
  std::vector<Point2> near_;   ///< scratch
  void judge(std::size_t r, double t_s, const Pose2& truth);
  /// Robot r's scan without the beams that hit where the others say they
  /// are (LocalizationParams::mask_robots).
  const sensors::LaserScan& maskRobots(std::size_t r,
                                       const sensors::LaserScan& scan,
                                       const Pose2& believed);
};

}  // namespace formsim::sim::detail
