// formsim formation: the follower control laws.
//
// Each law is a pure function of the tracking error (slot.h); the Controller
// classes wrap them so that a follower picks its law by name in the .ini
// (registry.h).
// The laws below use the error dynamics derived in slot.h (errorRate), which
// corrects the sign slips of thesis eqs. 2-14 and 3-18 on the b = x_d w_L
// terms: the thesis prints "- x_d w_L cos(alpha)" in 2-14 and
// "+ x_d w_L sin(alpha)" in 3-18; the direct derivation gives "+ b cos" and
// "- b sin" respectively.
#pragma once

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/formation/control.h"
#include "formsim/formation/slot.h"

namespace formsim::formation {

/// Gains of the Lyapunov direct-method law (thesis III.3.3).
struct LyapunovParams {
  double k1 = 5.0;  ///< gain on x_e [1/s], > 0 (thesis IV.4.2: 5)
  double k2 = 1.5;  ///< gain on y_e [1/s], > 0 (thesis IV.4.2: 1.5)
  void visit(params::Visitor& v);
};

/// Lyapunov direct method (thesis eq. 3-18, corrected):
///   v_F = a cos(alpha) - b sin(alpha) + k1 x_e
///   w_F = (a sin(alpha) + b cos(alpha) + k2 y_e) / d
/// With V = (x_e^2 + y_e^2)/2 this gives Vdot = -k1 x_e^2 - k2 y_e^2 exactly
/// (unsaturated), so the error decays at least as exp(-min(k1,k2) t).
Twist2 lyapunovLaw(const TrackingError& e, const LyapunovParams& p);

/// Gain and singularity guard of the feedback-linearisation law.
struct FeedbackLinearizationParams {
  double alpha0 = 1.0;  ///< error decay rate [1/s], > 0 (thesis III.2.2: 1)
  /// |d + x_e| is clamped to at least this [m] near the x_e = -d singularity.
  double min_denominator_m = 0.02;
  void visit(params::Visitor& v);
};

/// Feedback linearisation (thesis eqs. 3-10...3-12 with the new input
/// V = -alpha0 e, so that the closed loop is edot = -alpha0 e):
///   w_F = (a sin(alpha) + b cos(alpha) + alpha0 y_e) / (d + x_e)
///   v_F = a cos(alpha) - b sin(alpha) + alpha0 x_e + w_F y_e
/// The input matrix is singular at x_e = -d (the desired point on the
/// follower's wheel axle). There the denominator (d + x_e) is replaced by
/// sign(d + x_e) * min_denominator_m (sign + for exactly 0): the command stays
/// finite and continuous from either side; the exact linear decay holds
/// whenever |d + x_e| >= min_denominator_m.
Twist2 feedbackLinearizationLaw(const TrackingError& e,
                                const FeedbackLinearizationParams& p);

/// Burger actuator limits used to saturate a command.
struct SaturationParams {
  bool enabled = true;
  double max_v_mps = 0.22;    ///< |v| limit [m/s] (Burger datasheet)
  double max_w_radps = 2.84;  ///< |w| limit [rad/s] (Burger datasheet)
  double wheel_radius_m = 0.033;
  double wheel_separation_m = 0.160;
  /// Wheel-speed limit [rad/s]; 0.22/0.033 = 6.667 gives the 0.22 m/s top.
  double max_wheel_radps = 0.22 / 0.033;
  void visit(params::Visitor& v);
};

/// Scales (v, w) by one factor s in (0, 1] so that |v|, |w| and both wheel
/// speeds |v -+ w b/2| / r respect the limits. A common factor keeps the
/// commanded curvature w/v (the path shape) and the direction of motion.
Twist2 saturate(const Twist2& u, const SaturationParams& p);

/// The laws and the saturation as registered components (registry.h).
class LyapunovController final : public Controller {
 public:
  explicit LyapunovController(const LyapunovParams& p) : p_(p) {}
  Twist2 command(const ControlInput& in) override {
    return lyapunovLaw(in.error, p_);
  }
  const char* name() const override { return "lyapunov"; }

 private:
  LyapunovParams p_;
};

class FeedbackLinearizationController final : public Controller {
 public:
  explicit FeedbackLinearizationController(const FeedbackLinearizationParams& p)
      : p_(p) {}
  Twist2 command(const ControlInput& in) override {
    return feedbackLinearizationLaw(in.error, p_);
  }
  const char* name() const override { return "feedback_linearization"; }

 private:
  FeedbackLinearizationParams p_;
};

class SaturationFilter final : public CommandFilter {
 public:
  explicit SaturationFilter(const SaturationParams& p) : p_(p) {}
  Twist2 filter(const ControlInput&, const Twist2& u) override {
    return saturate(u, p_);
  }
  const char* name() const override { return "saturation"; }
  const SaturationParams& params() const { return p_; }

 private:
  SaturationParams p_;
};

}  // namespace formsim::formation
