#include "formsim/localization/params.h"

namespace formsim::localization {

void LocalizationParams::visit(params::Visitor& v) {
  const auto pos = params::Range::positive();
  v.choice("method", method, {"auto", "pf", "odometry", "ground_truth"},
           "every robot's localization unless its section says `localization "
           "= ...`: pf (MRPT's particle filter on the map with its laser), "
           "odometry, ground_truth, or auto (pf for a robot with a laser in a "
           "world with a map, otherwise odometry)");
  v.integer("initial_particles", initial_particles, "-",
            "pf: particles drawn around the initial guess",
            params::Range::closed(10, 100000));
  v.integer("min_particles", min_particles, "-",
            "pf: KLD-sampling's lower bound",
            params::Range::closed(10, 100000));
  v.integer("max_particles", max_particles, "-",
            "pf: KLD-sampling's upper bound",
            params::Range::closed(10, 100000));
  v.real("kld_bin_xy_m", kld_bin_xy_m, "m", "pf: KLD bin size in x and y",
         params::Range::closed(0.001, 10.0));
  v.real("kld_bin_theta_rad", kld_bin_theta_rad, "rad",
         "pf: KLD bin size in heading", params::Range::closed(0.001, 3.15));
  v.real("kld_delta", kld_delta, "-",
         "pf: KLD's delta (1 - the quantile of the bound)",
         params::Range::open(0.0, 1.0));
  v.real("kld_epsilon", kld_epsilon, "-",
         "pf: KLD's epsilon (the bound on the KL divergence)",
         params::Range::open(0.0, 1.0));
  v.real("init_std_xy_m", init_std_xy_m, "m",
         "pf: std of the initial particles around the guess, x and y", pos);
  v.real("init_std_theta_rad", init_std_theta_rad, "rad",
         "pf: std of the initial particles' heading", pos);
  v.real("initial_error_x_m", initial_error_x_m, "m",
         "pf: the guess is the start pose plus this (a wrong guess)",
         params::Range::closed(-100.0, 100.0));
  v.real("initial_error_y_m", initial_error_y_m, "m",
         "pf: the guess's error in y", params::Range::closed(-100.0, 100.0));
  v.real("initial_error_theta_rad", initial_error_theta_rad, "rad",
         "pf: the guess's error in heading",
         params::Range::closed(-3.15, 3.15));
  v.real("sigma_hit_m", sigma_hit_m, "m",
         "pf: likelihood field's std of a hit (MRPT LF_stdHit)",
         params::Range::closed(0.001, 10.0));
  v.integer("beam_decimation", beam_decimation, "-",
            "pf: every n-th beam enters the likelihood (MRPT LF_decimation)",
            params::Range::closed(1, 1000));
  v.real("max_corr_distance_m", max_corr_distance_m, "m",
         "pf: a hit farther than this from any wall counts as this far (MRPT "
         "LF_maxCorrsDistance)",
         params::Range::closed(0.01, 10.0));
  v.real("z_hit", z_hit, "-",
         "pf: weight of the hit model against random returns (MRPT LF_zHit; "
         "LF_zRandom = 1 - z_hit)",
         params::Range::open(0.0, 1.0));
  v.real("motion_std_xy_m", motion_std_xy_m, "m",
         "pf: motion noise per update in x and y, whatever the motion (MRPT "
         "minStdXY)",
         params::Range::closed(0.0, 1.0));
  v.real("motion_std_theta_rad", motion_std_theta_rad, "rad",
         "pf: motion noise per update in heading (MRPT minStdPHI)",
         params::Range::closed(0.0, 1.0));
  v.real("motion_std_xy_per_m", motion_std_xy_per_m, "m/m",
         "pf: motion noise in x and y per metre travelled (MRPT a1)",
         params::Range::closed(0.0, 10.0));
  v.real("motion_std_theta_per_rad", motion_std_theta_per_rad, "rad/rad",
         "pf: motion noise in heading per radian turned (MRPT a4)",
         params::Range::closed(0.0, 10.0));
  v.real("update_min_travel_m", update_min_travel_m, "m",
         "pf: a scan updates the filter once the odometry moved this far "
         "since the last update (or turned update_min_turn_rad); standing "
         "still it holds, as AMCL's update_min_d",
         params::Range::closed(0.0, 10.0));
  v.real("update_min_turn_rad", update_min_turn_rad, "rad",
         "pf: or once it turned this much (AMCL's update_min_a)",
         params::Range::closed(0.0, 6.3));
  v.flag("mask_robots", mask_robots,
         "pf: leave out of the update the beams whose hit lies on another "
         "robot, where that robot's own estimate puts it (what its "
         "broadcasts say, taken without the link's delay and loss): the "
         "robots are not in the map");
  v.real("mask_margin_m", mask_margin_m, "m",
         "pf: a hit within the footprint's circumscribed radius plus this of "
         "another robot's estimated footprint centre is masked",
         params::Range::closed(0.0, 2.0));
  v.real("lost_error_m", lost_error_m, "m",
         "lost when the estimate is farther than this from ground truth "
         "(any method); recovered below half of it",
         pos);
  v.real("lost_spread_m", lost_spread_m, "m",
         "pf: lost when the particles' xy std exceeds this; recovered below "
         "half of it",
         pos);
}

const char* const* methodNames() {
  static const char* const names[] = {"auto", "pf", "odometry", "ground_truth",
                                      nullptr};
  return names;
}

const char* toString(Method m) {
  switch (m) {
    case Method::pf:
      return "pf";
    case Method::odometry:
      return "odometry";
    case Method::ground_truth:
      return "ground_truth";
  }
  return "?";
}

}  // namespace formsim::localization
