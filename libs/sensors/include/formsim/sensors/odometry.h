// formsim sensors: wheel encoders and odometry with MRPT's motion models.
//
// Each control tick the robot's wheel rotations (from the physics backend:
// what the robot's true wheels turned) are quantised to encoder ticks
// (Dynamixel XL430: 4096 ticks/rev) and the tick increments turned into a
// pose increment with the odometry's own wheel model, the nominal radius
// and separation. The heading comes from the wheels or, as on a Burger,
// from the IMU's gyro (heading = imu: formsim/sensors/gyro.h).
//
// The default, "burger", is a TurtleBot3 Burger's odometry, whose drift
// comes from its source: the plant's wheels are not the nominal ones
// (per-robot radius and track errors, drawn by drawWheelErrors() and given
// to the plant, formsim/physics/true_wheels.h), the wheels slip where the
// physics makes them (ODE), and the gyro has its noise, bias and scale
// error. The ticks count what the true wheels turned, so odometry
// recomputed from a rawlog's ticks with the nominal wheels drifts exactly
// as formsim's own (heading = wheels; with the IMU, from the ticks and the
// rawlog's IMU records). Figures: docs/odometry.md.
//
// "gaussian" and "thrun" perturb each increment with one of MRPT's
// probabilistic motion models (mrpt::obs::CActionRobotMovement2D, on the
// exact plant): the drift is then added after the ticks, heading included
// (heading = imu does not apply). "none": exact wheels, an exact gyro.
//
// MRPT samples from its global generator; formsim reseeds that generator
// from the robot's own stream right before each draw, so every robot's
// noise is its own seeded stream and runs are reproducible.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/physics/backend.h"
#include "formsim/physics/true_wheels.h"

namespace formsim::sensors {

struct OdometryParams {
  /// burger | none | gaussian | thrun
  std::string noise_model = "burger";
  /// The wheel model the odometry integrates with (defaults: the Burger's).
  double wheel_radius_m = 0.033;
  double wheel_separation_m = 0.160;
  double ticks_per_rev = 4096.0;
  // MRPT TOptions_GaussianModel (applied per increment, i.e. per tick).
  double gaussian_a1 = 0.01;   ///< xy std per metre travelled [m/m]
  double gaussian_a2 = 0.001;  ///< xy std per radian turned [m/rad]
  double gaussian_a3 = 0.01;   ///< heading std per metre [rad/m]
  double gaussian_a4 = 0.05;   ///< heading std per radian [rad/rad]
  double gaussian_min_std_xy_m = 0.0;
  double gaussian_min_std_phi_rad = 0.0;
  // MRPT TOptions_ThrunModel.
  double thrun_alpha1_rot_rot = 0.05;
  double thrun_alpha2_rot_trans = 0.001;
  double thrun_alpha3_trans_trans = 0.01;
  double thrun_alpha4_trans_rot = 0.001;
  double thrun_additional_std_xy_m = 0.0;
  double thrun_additional_std_phi_rad = 0.0;
  // burger (docs/odometry.md): the plant's true wheels.
  double burger_radius_std = 0.0005;     ///< per wheel, relative [-]
  double burger_separation_std = 0.004;  ///< relative [-]
  /// imu | wheels: where the odometry's heading comes from (burger, none).
  std::string heading = "imu";
  void visit(params::Visitor& v);
};

/// Odometry of one robot.
class WheelOdometry {
 public:
  WheelOdometry(const OdometryParams& p, const Pose2& start, Rng rng);

  /// Reads the wheels (true rotation since start) and integrates one
  /// increment over dt_s (for the speed estimate). `imu_yaw_rad`: the
  /// gyro's integrated yaw now, the heading with heading = imu (ignored
  /// otherwise; NaN: the wheels' heading).
  void update(const physics::WheelAngles& wheels, double dt_s,
              double imu_yaw_rad = kNoImu);
  static constexpr double kNoImu = std::numeric_limits<double>::quiet_NaN();
  /// Whether the heading comes from the IMU (heading = imu with the burger
  /// or none model).
  bool headingFromImu() const { return imu_heading_; }

  /// Odometry pose in W (starts at the robot's true start pose).
  const Pose2& pose() const { return pose_; }
  /// Speeds from the last (noise-free) tick increment over dt.
  const Twist2& twist() const { return twist_; }
  /// Encoder counts since start.
  std::int64_t ticksLeft() const { return ticks_l_; }
  std::int64_t ticksRight() const { return ticks_r_; }
  /// Encoder counts of both wheels, to difference later.
  struct Counts {
    std::int64_t left = 0, right = 0;
  };
  Counts counts() const { return {ticks_l_, ticks_r_}; }
  /// Mean speeds since the counts `earlier` were read, dt_s ago, from the
  /// encoder counts with the odometry's wheel model (noise-free, like
  /// twist()). Over a window of several ticks the encoder quantisation
  /// shrinks accordingly: one tick in 10 ms is 5 mm/s and 0.03 rad/s on a
  /// Burger, over 50 ms a fifth of that. {0, 0} for dt_s <= 0.
  Twist2 twistSince(const Counts& earlier, double dt_s) const;
  /// Last pose increment before and after noise, in the robot frame.
  const Pose2& lastIncrement() const { return inc_; }
  const Pose2& lastNoisyIncrement() const { return noisy_inc_; }

 private:
  OdometryParams p_;
  Pose2 pose_;
  Twist2 twist_;
  Pose2 inc_, noisy_inc_;
  std::int64_t ticks_l_ = 0, ticks_r_ = 0;
  Rng rng_;
  bool noisy_ = false;  ///< gaussian or thrun: noise on each increment
  bool imu_heading_ = false;
  double imu_yaw_ = 0.0;  ///< the gyro's yaw at the last update (start: the
                          ///< start heading, where the gyro starts)
};

/// The plant's true wheels for one robot with odometry `p`: with the burger
/// model each wheel's radius and the track off by relative errors of std
/// burger_radius_std and burger_separation_std, drawn from `rng`; exact
/// wheels for the other models.
physics::WheelErrors drawWheelErrors(const OdometryParams& p, Rng& rng);

/// One draw of MRPT's motion model `p` (gaussian, thrun; the others return
/// `inc`) for the noise-free increment `inc` (robot frame), seeded from
/// `rng`. Exposed for the statistical tests.
Pose2 sampleMotionModel(const OdometryParams& p, const Pose2& inc, Rng& rng);

}  // namespace formsim::sensors
