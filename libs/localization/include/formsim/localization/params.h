// formsim localization: how a robot knows where it is ([localization]).
//
// Each robot has one localization method, [localization] method or its own
// section's `localization` key:
//   pf            MRPT's Monte Carlo localization (CMonteCarloLocalization2D,
//                 mrpt-slam) on the world's occupancy grid, fed with the
//                 robot's own scans and odometry increments, as a real
//                 Burger runs AMCL on its LDS-01 (particle_filter.h);
//   odometry      its wheel (+ IMU) odometry alone;
//   ground_truth  a perfect localizer;
//   auto          (the default) pf for a robot that carries a laser in a
//                 world with a map, odometry otherwise.
// What the robot believes is what everything of its own uses: the reactive
// navigator, the state it broadcasts, its law and its avoidance filters.
#pragma once

#include <cstdint>
#include <string>

#include "formsim/core/params.h"

namespace formsim::localization {

struct LocalizationParams {
  std::string method = "auto";
  // The filter's particles: KLD-sampling (Fox 2003) between these bounds.
  std::int64_t initial_particles = 2000;
  std::int64_t min_particles = 100;
  std::int64_t max_particles = 5000;
  double kld_bin_xy_m = 0.10;
  double kld_bin_theta_rad = 0.1745329;  ///< 10 deg
  double kld_delta = 0.02;
  double kld_epsilon = 0.05;
  // Initial guess: Gaussian around the configured start pose (plus a
  // deliberate error, for tests of a wrong guess).
  double init_std_xy_m = 0.3;
  double init_std_theta_rad = 0.15;
  double initial_error_x_m = 0.0;
  double initial_error_y_m = 0.0;
  double initial_error_theta_rad = 0.0;
  // The observation model: MRPT's likelihood field (Thrun).
  double sigma_hit_m = 0.10;
  std::int64_t beam_decimation = 3;
  double max_corr_distance_m = 0.3;
  double z_hit = 0.95;
  // The motion model between updates (MRPT's Gaussian model on the
  // odometry increment).
  double motion_std_xy_m = 0.005;          ///< per update, whatever the motion
  double motion_std_theta_rad = 0.005;     ///< per update (0.3 deg)
  double motion_std_xy_per_m = 0.05;       ///< per metre travelled
  double motion_std_theta_per_rad = 0.05;  ///< per radian turned
  // As AMCL (update_min_d, update_min_a): a scan updates the filter only
  // once the robot moved this far or turned this much since the last
  // update; standing still, the filter holds (its particles would only
  // diffuse by the motion noise).
  double update_min_travel_m = 0.02;
  double update_min_turn_rad = 0.02;
  // The other robots are not in the map: a beam whose hit lies within
  // mask_margin_m of another robot's footprint, where that robot says it
  // is, is left out of the update.
  bool mask_robots = true;
  double mask_margin_m = 0.10;
  // When a localization counts as lost (an event) and recovered.
  double lost_error_m = 0.30;   ///< true position error beyond this
  double lost_spread_m = 0.25;  ///< or the particles' xy std beyond this
  void visit(params::Visitor& v);
};

/// The methods, resolved.
enum class Method { pf, odometry, ground_truth };
/// The accepted values of `method` (and of a robot's `localization`).
const char* const* methodNames();
/// "pf", "odometry", "ground_truth".
const char* toString(Method m);

}  // namespace formsim::localization
