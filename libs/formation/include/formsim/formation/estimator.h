// formsim formation: estimators of the leader's state from its broadcasts.
//
// The leader broadcasts its pose and twist (thesis IV.1: it shares its
// odometry); a follower receives them, possibly noisy, late or not at all,
// and estimates the leader state x = (x, y, theta, v, w) with the unicycle
// model: pose integrated exactly along the arc, v and w held constant.
// The measurement is the whole state, so H = I (thesis eq. 3-19).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"

namespace formsim::formation {

/// Leader state (or a measurement of it). Units: m, m, rad, m/s, rad/s.
struct LeaderState {
  Pose2 pose;
  Twist2 twist;
};

/// One received broadcast: the leader's state as sent at time stamp_s.
struct LeaderMeasurement {
  double stamp_s = 0.0;  ///< leader-side time the state refers to [s]
  LeaderState state;
};

/// A leader-state estimator. Call step() once per control tick with the
/// tick time and the message received since the previous tick, if any.
class LeaderEstimator {
 public:
  virtual ~LeaderEstimator() = default;

  /// Advances the estimate to time t_s and fuses `z` if given.
  /// - Before the first measurement the estimator is uninitialised and the
  ///   state is meaningless (check initialized()).
  /// - The first measurement initialises the state.
  /// - With no measurement the estimator predicts only.
  /// - A late message (stamp < t_s) is brought to t_s with the unicycle
  ///   model from its own pose and twist before fusing; a message older than
  ///   the newest one already fused is ignored (out of order).
  /// - A message with a non-finite field is ignored (predict only), so one
  ///   corrupt broadcast cannot poison the estimate.
  void step(double t_s, const LeaderMeasurement* z);

  bool initialized() const { return initialized_; }
  /// Stamp of the newest message fused so far [s] (0 before the first).
  double lastStamp() const { return last_stamp_s_; }
  /// The estimate at the time of the last step().
  const LeaderState& state() const { return x_; }
  /// cos and sin of the estimate's heading, kept with it (a swarm's
  /// followers need them every tick; computing them once saves a sin/cos).
  double cosHeading() const { return cos_th_; }
  double sinHeading() const { return sin_th_; }
  virtual const char* name() const = 0;

 protected:
  /// Propagate x_ (and covariances, if any) by dt_s >= 0.
  virtual void predict(double dt_s) = 0;
  /// Fuse measurement z, already expressed at the current time.
  virtual void correct(const LeaderState& z) = 0;
  /// Called on the first measurement, after x_ = z.
  virtual void onInit(const LeaderState& z) { (void)z; }
  /// x_ = predictUnicycle(x_, dt_s), reusing the kept cos/sin of x_'s heading.
  void predictState(double dt_s);

  LeaderState x_;

 private:
  void refreshTrig();
  double cos_th_ = 1.0, sin_th_ = 0.0, trig_th_ = 0.0;

  bool initialized_ = false;
  double t_s_ = 0.0;
  double last_stamp_s_ = 0.0;
};

/// The state as a 5-vector (x, y, theta, v, w) and back.
using Vec5 = std::array<double, 5>;
Vec5 toVec(const LeaderState& s);
LeaderState fromVec(const Vec5& v);
/// z - x with the heading component wrapped to (-pi, pi].
Vec5 innovation(const LeaderState& z, const LeaderState& x);

/// Unicycle prediction of a leader state by dt_s (v, w held).
LeaderState predictUnicycle(const LeaderState& s, double dt_s);

/// SVSF parameters (Habibi 2007; thesis eqs. 3-19...3-27).
struct SvsfParams {
  /// Convergence-rate memory gamma in (0, 1) (thesis eq. 3-24).
  double gamma = 0.1;
  /// Smoothing boundary layer psi per state (thesis eq. 3-27): inside it the
  /// gain is proportional, outside it switches. Pick it well above the
  /// noise: inside the layer a correction moves the estimate by |e| / psi
  /// of the innovation, so a wide layer averages more. psi_xy = 0.3 m
  /// (docs/robustness.md): at 5 cm position noise 0.45-0.48 x the raw RMSE
  /// on a unicycle, 0.48 x the raw formation error in the simulator (0.1 m:
  /// 0.91 x and 0.80 x), with no measurable cost in tracking or recovery.
  double psi_x_m = 0.30;
  double psi_y_m = 0.30;
  double psi_theta_rad = 0.10;
  double psi_v_mps = 0.05;
  double psi_w_radps = 0.10;
  /// "sat" (smooth, eq. 3-27) or "sign" (switching, eq. 3-24: chatters).
  std::string gain = "sat";
  void visit(params::Visitor& v);
};

/// Smooth Variable Structure Filter:
///   e_{k+1|k}   = z_{k+1} - x_{k+1|k}
///   K           = diag(gamma |e_{k|k}| + |e_{k+1|k}|) sat(e_{k+1|k} / psi)
///   x_{k+1|k+1} = x_{k+1|k} + K       (H = I, so H+ = I)
///   e_{k+1|k+1} = z_{k+1} - x_{k+1|k+1}, kept for the next step.
/// Angles wrap. The thesis's eq. 3-26 reuses the a-priori symbol for the
/// a-posteriori error; it is the latter that the next gain needs.
class SvsfEstimator final : public LeaderEstimator {
 public:
  explicit SvsfEstimator(const SvsfParams& p);
  const char* name() const override { return "svsf"; }

 protected:
  void predict(double dt_s) override;
  void correct(const LeaderState& z) override;
  void onInit(const LeaderState& z) override;

 private:
  SvsfParams p_;
  Vec5 psi_;
  Vec5 e_post_{};  ///< e_{k|k}
  bool use_sat_ = true;
};

/// EKF parameters: random-walk process noise and measurement noise.
struct EkfParams {
  double q_xy_m2ps = 1e-4;       ///< pose x, y process noise density [m^2/s]
  double q_theta_rad2ps = 1e-4;  ///< heading process noise density [rad^2/s]
  double q_v_m2ps3 = 1e-2;       ///< linear acceleration noise [m^2/s^3]
  double q_w_rad2ps3 = 1e-2;     ///< angular acceleration noise [rad^2/s^3]
  double r_xy_m = 0.05;          ///< measurement std dev of x, y [m]
  double r_theta_rad = 0.05;     ///< measurement std dev of heading [rad]
  double r_v_mps = 0.02;         ///< measurement std dev of v [m/s]
  double r_w_radps = 0.05;       ///< measurement std dev of w [rad/s]
  void visit(params::Visitor& v);
};

/// Extended Kalman filter on the same unicycle model (the baseline users
/// compare the SVSF against). Prediction integrates the arc exactly; the
/// covariance uses the Jacobian of the first-order (Euler) model.
class EkfEstimator final : public LeaderEstimator {
 public:
  explicit EkfEstimator(const EkfParams& p);
  ~EkfEstimator() override;
  const char* name() const override { return "ekf"; }
  /// Covariance diagonal (for tests and diagnostics).
  Vec5 covarianceDiagonal() const;

 protected:
  void predict(double dt_s) override;
  void correct(const LeaderState& z) override;
  void onInit(const LeaderState& z) override;

 private:
  struct Impl;
  EkfParams p_;
  std::unique_ptr<Impl> impl_;
};

/// Pass-through: the last received measurement, held between messages.
class RawEstimator final : public LeaderEstimator {
 public:
  const char* name() const override { return "raw"; }

 protected:
  void predict(double) override {}
  void correct(const LeaderState& z) override { x_ = z; }
};

}  // namespace formsim::formation
