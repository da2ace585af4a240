// formsim sensors: the Burger's yaw-rate gyro (the OpenCR board's IMU).
//
// A TurtleBot3 Burger's firmware takes its odometry heading from the IMU on
// the OpenCR board, not from the wheels (ROBOTIS turtlebot3_core,
// calcOdometry; turtlebot3_node's burger.yaml, use_imu: true). The gyro is
// modelled per robot, at the control rate, as
//
//   m_k = w_k (1 + s) + c + g_k + n_k,    yaw_k = yaw_k-1 + m_k dt
//
// with w_k the true yaw rate over the tick (ground truth heading change over
// dt), s the scale-factor error (drawn once: std scale_std), c the bias
// left by the start-up calibration (drawn once: the gyro averaged at rest
// over calibration_s, std noise_density / sqrt(calibration_s)), g_k the
// bias wandering from there (first-order Gauss-Markov, std
// bias_instability, correlation time bias_correlation_s, g_0 = 0) and n_k
// the white rate noise of density noise_density (std noise_density /
// sqrt(dt) per sample: an angle random walk of noise_density sqrt(t)).
// What is datasheet and what is assumed: docs/odometry.md.
#pragma once

#include "formsim/core/params.h"
#include "formsim/core/rng.h"

namespace formsim::sensors {

struct GyroParams {
  /// MPU-9250 datasheet: rate noise spectral density 0.01 deg/s/sqrt(Hz).
  double noise_density = 0.01 * 3.141592653589793 / 180.0;
  /// Assumed (the datasheet gives none): 0.005 deg/s (18 deg/h).
  double bias_instability_radps = 0.005 * 3.141592653589793 / 180.0;
  double bias_correlation_s = 100.0;  ///< assumed
  double calibration_s = 1.0;         ///< assumed: averaged at rest [s]
  /// Assumed 0.5 % (the datasheet's tolerance is +-3 %).
  double scale_std = 0.005;
  void visit(params::Visitor& v);
};

class Gyro {
 public:
  /// `exact`: no error at all (odometry noise_model = none).
  Gyro(const GyroParams& p, double yaw0_rad, bool exact, Rng rng);

  /// One sample over a tick of dt_s [s] in which the robot truly turned
  /// dtheta_rad.
  void update(double dtheta_rad, double dt_s);

  /// Integrated yaw since start [rad] (unwrapped; starts at yaw0).
  double yaw() const { return yaw_; }
  /// The last sample's measured rate [rad/s].
  double rate() const { return rate_; }
  /// This robot's drawn errors.
  double scaleError() const { return scale_; }
  double calibrationBias() const { return bias0_; }
  /// The current bias, calibration residual plus wander [rad/s].
  double bias() const { return bias0_ + wander_; }

 private:
  GyroParams p_;
  bool exact_;
  Rng rng_;
  double yaw_, rate_ = 0.0;
  double scale_ = 0.0, bias0_ = 0.0, wander_ = 0.0;
};

}  // namespace formsim::sensors
