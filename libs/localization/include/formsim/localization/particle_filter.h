// formsim localization: MRPT's Monte Carlo localization of one robot.
//
// mrpt::slam::CMonteCarloLocalization2D run by mrpt::bayes::CParticleFilter
// (standard proposal, KLD-sampling between min_particles and
// max_particles) on the world's occupancy grid with MRPT's likelihood field
// (Thrun): per update, the odometry increment since the previous update
// through MRPT's Gaussian motion model, then the scan's likelihood. The
// particles start Gaussian around the initial guess.
//
// The estimate between updates is the filter's mean moved on by the
// odometry since the update (as AMCL's map -> odom transform does):
// ParticleFilter::poseNow().
//
// MRPT draws from its global generator: it is reseeded from the robot's own
// stream right before each update, so every robot's filter is its own
// seeded stream and runs are reproducible.
#pragma once

#include <memory>

#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/localization/params.h"
#include "formsim/sensors/laser.h"

namespace mrpt::maps {
class COccupancyGridMap2D;
}
namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::localization {

/// The map every filter of a world weighs its scans against: a copy of the
/// world's binarised grid (unknown cells as the world takes them: occupied
/// by default) with the likelihood options of `p` and `laser`. Its
/// likelihood cache fills on first use; one map may serve every robot's
/// filter of one simulation (not shared across threads).
std::shared_ptr<mrpt::maps::COccupancyGridMap2D> likelihoodMap(
    const world::OccupancyWorld& w, const LocalizationParams& p,
    const sensors::LaserParams& laser);

class ParticleFilter {
 public:
  /// Particles around `guess`; `odometry` is the robot's odometry pose now.
  ParticleFilter(const LocalizationParams& p,
                 std::shared_ptr<mrpt::maps::COccupancyGridMap2D> map,
                 const sensors::LaserParams& laser, const Pose2& guess,
                 const Pose2& odometry, Rng rng);
  ~ParticleFilter();
  ParticleFilter(ParticleFilter&&) noexcept;
  ParticleFilter& operator=(ParticleFilter&&) noexcept;

  /// One update with `scan`, taken when the odometry read `odometry`, if
  /// the robot moved at least update_min_travel_m or turned
  /// update_min_turn_rad since the last one; returns whether it updated.
  bool update(const sensors::LaserScan& scan, const Pose2& odometry);

  /// The filter's mean at the last update (or the guess).
  const Pose2& mean() const { return mean_; }
  /// The estimate now: the mean moved on by the odometry since the update.
  Pose2 poseNow(const Pose2& odometry) const;
  /// The particles' std in x and y (the larger axis) and heading.
  double spreadXY() const { return spread_xy_; }
  double spreadTheta() const { return spread_th_; }
  std::size_t particles() const;
  std::size_t updates() const { return updates_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Pose2 mean_;
  Pose2 odometry_at_mean_;
  double spread_xy_ = 0.0, spread_th_ = 0.0;
  std::size_t updates_ = 0;
  void summarise();
};

}  // namespace formsim::localization
