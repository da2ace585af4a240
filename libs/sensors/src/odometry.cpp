#include "formsim/sensors/odometry.h"

#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/random/RandomGenerators.h>

#include <cmath>

#include "formsim/core/unicycle.h"

namespace formsim::sensors {

void OdometryParams::visit(params::Visitor& v) {
  const auto nn = params::Range::nonNegative();
  v.choice("noise_model", noise_model, {"burger", "none", "gaussian", "thrun"},
           "odometry noise: burger (a TurtleBot3 Burger's wheel odometry: "
           "per-robot wheel radius and separation errors plus a random walk "
           "in distance and angle, docs/odometry.md), none, or an MRPT "
           "motion model perturbing each increment (gaussian, thrun)");
  v.real("wheel_radius_m", wheel_radius_m, "m",
         "wheel radius the odometry assumes", params::Range::positive());
  v.real("wheel_separation_m", wheel_separation_m, "m",
         "wheel separation the odometry assumes", params::Range::positive());
  v.real("ticks_per_rev", ticks_per_rev, "ticks/rev", "encoder resolution",
         params::Range::atLeast(1.0));
  v.real("gaussian_a1", gaussian_a1, "m/m",
         "gaussian: xy std per metre travelled (MRPT a1)", nn);
  v.real("gaussian_a2", gaussian_a2, "m/rad",
         "gaussian: xy std per radian turned (MRPT a2)", nn);
  v.real("gaussian_a3", gaussian_a3, "rad/m",
         "gaussian: heading std per metre travelled (MRPT a3)", nn);
  v.real("gaussian_a4", gaussian_a4, "rad/rad",
         "gaussian: heading std per radian turned (MRPT a4)", nn);
  v.real("gaussian_min_std_xy_m", gaussian_min_std_xy_m, "m",
         "gaussian: xy std added to every increment (MRPT minStdXY)", nn);
  v.real("gaussian_min_std_phi_rad", gaussian_min_std_phi_rad, "rad",
         "gaussian: heading std added to every increment (MRPT minStdPHI)", nn);
  v.real("thrun_alpha1_rot_rot", thrun_alpha1_rot_rot, "-",
         "thrun: rotation noise from rotation", nn);
  v.real("thrun_alpha2_rot_trans", thrun_alpha2_rot_trans, "rad/m",
         "thrun: rotation noise from translation", nn);
  v.real("thrun_alpha3_trans_trans", thrun_alpha3_trans_trans, "-",
         "thrun: translation noise from translation", nn);
  v.real("thrun_alpha4_trans_rot", thrun_alpha4_trans_rot, "m/rad",
         "thrun: translation noise from rotation", nn);
  v.real("thrun_additional_std_xy_m", thrun_additional_std_xy_m, "m",
         "thrun: xy std added to every increment", nn);
  v.real("thrun_additional_std_phi_rad", thrun_additional_std_phi_rad, "rad",
         "thrun: heading std added to every increment", nn);
  v.real("burger_radius_std", burger_radius_std, "-",
         "burger: std of each true wheel's radius error, relative, drawn "
         "once per robot (the plant's wheels; a straight drive curves)",
         nn);
  v.real("burger_separation_std", burger_separation_std, "-",
         "burger: std of the true track's error, relative, drawn once per "
         "robot (turns are over- or under-counted by wheel heading)",
         nn);
  v.choice("heading", heading, {"imu", "wheels"},
           "burger, none: the odometry's heading from the IMU's gyro ([imu]; "
           "as a Burger's firmware) or from the wheels");
}

Pose2 sampleMotionModel(const OdometryParams& p, const Pose2& inc, Rng& rng) {
  if (p.noise_model != "gaussian" && p.noise_model != "thrun") return inc;
  using mrpt::obs::CActionRobotMovement2D;
  CActionRobotMovement2D::TMotionModelOptions o;
  if (p.noise_model == "gaussian") {
    o.modelSelection = CActionRobotMovement2D::mmGaussian;
    o.gaussianModel = {p.gaussian_a1,           p.gaussian_a2,
                       p.gaussian_a3,           p.gaussian_a4,
                       p.gaussian_min_std_xy_m, p.gaussian_min_std_phi_rad};
  } else {
    o.modelSelection = CActionRobotMovement2D::mmThrun;
    o.thrunModel.nParticlesCount = 1;  // one draw is all we need
    o.thrunModel.alfa1_rot_rot = static_cast<float>(p.thrun_alpha1_rot_rot);
    o.thrunModel.alfa2_rot_trans = static_cast<float>(p.thrun_alpha2_rot_trans);
    o.thrunModel.alfa3_trans_trans =
        static_cast<float>(p.thrun_alpha3_trans_trans);
    o.thrunModel.alfa4_trans_rot = static_cast<float>(p.thrun_alpha4_trans_rot);
    o.thrunModel.additional_std_XY =
        static_cast<float>(p.thrun_additional_std_xy_m);
    o.thrunModel.additional_std_phi =
        static_cast<float>(p.thrun_additional_std_phi_rad);
  }
  // MRPT draws from its global generator: replace it with one seeded from
  // our own stream. A fresh object, not randomize(): randomize() reseeds the
  // engine but keeps the std::normal_distribution's cached spare sample, so
  // a draw would depend on the previous robot's.
  mrpt::random::getRandomGenerator() = mrpt::random::CRandomGenerator(
      static_cast<std::uint32_t>(rng.nextU64() >> 32));
  CActionRobotMovement2D act;
  act.computeFromOdometry(mrpt::poses::CPose2D(inc.x, inc.y, inc.theta), o);
  mrpt::poses::CPose2D s;
  act.drawSingleSample(s);
  return {s.x(), s.y(), s.phi()};
}

physics::WheelErrors drawWheelErrors(const OdometryParams& p, Rng& rng) {
  physics::WheelErrors e;
  if (p.noise_model != "burger") return e;
  e.left_radius = rng.normal(0.0, p.burger_radius_std);
  e.right_radius = rng.normal(0.0, p.burger_radius_std);
  e.separation = rng.normal(0.0, p.burger_separation_std);
  return e;
}

WheelOdometry::WheelOdometry(const OdometryParams& p, const Pose2& start,
                             Rng rng)
    : p_(p),
      pose_(start),
      rng_(rng),
      noisy_(p.noise_model == "gaussian" || p.noise_model == "thrun"),
      imu_heading_(!noisy_ && p.heading == "imu"),
      imu_yaw_(start.theta) {}

void WheelOdometry::update(const physics::WheelAngles& wheels, double dt_s,
                           double imu_yaw_rad) {
  const double ticks_per_rad = p_.ticks_per_rev / kTwoPi;
  const auto tl =
      static_cast<std::int64_t>(std::floor(wheels.left_rad * ticks_per_rad));
  const auto tr =
      static_cast<std::int64_t>(std::floor(wheels.right_rad * ticks_per_rad));
  const double k = p_.wheel_radius_m / ticks_per_rad;  // metres per tick
  const double sl = static_cast<double>(tl - ticks_l_) * k;
  const double sr = static_cast<double>(tr - ticks_r_) * k;
  ticks_l_ = tl;
  ticks_r_ = tr;
  const double ds = 0.5 * (sl + sr);
  const double dth = (sr - sl) / p_.wheel_separation_m;
  // The increment of a unicycle moving along an arc (exact for constant
  // wheel speeds over the tick).
  inc_ = integrateUnicycle({0.0, 0.0, 0.0}, {ds, dth}, 1.0);
  if (imu_heading_ && !std::isnan(imu_yaw_rad)) {
    // As the Burger's firmware: the distance from the ticks, the turn from
    // the IMU's yaw since the last update.
    const double turn = imu_yaw_rad - imu_yaw_;
    imu_yaw_ = imu_yaw_rad;
    noisy_inc_ = integrateUnicycle({0.0, 0.0, 0.0}, {ds, turn}, 1.0);
  } else {
    noisy_inc_ = noisy_ ? sampleMotionModel(p_, inc_, rng_) : inc_;
  }
  pose_ = compose(pose_, noisy_inc_);
  if (dt_s > 0.0) twist_ = {ds / dt_s, dth / dt_s};
}
Twist2 WheelOdometry::twistSince(const Counts& earlier, double dt_s) const {
  if (!(dt_s > 0.0)) return {0.0, 0.0};
  const double k = p_.wheel_radius_m * kTwoPi / p_.ticks_per_rev;
  const double sl = static_cast<double>(ticks_l_ - earlier.left) * k;
  const double sr = static_cast<double>(ticks_r_ - earlier.right) * k;
  return {0.5 * (sl + sr) / dt_s, (sr - sl) / (p_.wheel_separation_m * dt_s)};
}

}  // namespace formsim::sensors
