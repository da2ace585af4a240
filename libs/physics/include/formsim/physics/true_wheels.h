// formsim physics: robots whose wheels are not the nominal ones.
//
// A real Burger's wheels are not exactly the 0.033 m / 0.160 m its firmware
// and its odometry assume: each tyre's effective radius and the effective
// track (the contact patches) differ a little, robot by robot. Those
// differences are the systematic part of wheel odometry's drift (Borenstein
// and Feng, UMBmark, IEEE Trans. Robotics and Automation 12(6), 1996), and
// they live in the plant, not in the odometry: the encoders count what the
// wheels really turned.
//
// TrueWheelsBackend wraps a plant built on the nominal wheels and gives
// each robot its true wheels (relative errors of the left and right radius
// and of the track):
//  - a command (v, w) is turned into wheel speeds with the nominal wheels,
//    as the firmware does: w_l = (v - w b/2) / r, w_r = (v + w b/2) / r;
//    the true wheels at those speeds move the robot at
//    v' = (r_l w_l + r_r w_r) / 2, w' = (r_r w_r - r_l w_l) / b', which is
//    what the wrapped plant is asked for;
//  - the wheel angles are the true wheels' rotation: the wrapped plant's
//    nominal wheels' rim travel (s_l, s_r) gives the robot's advance and
//    turn, ds = (s_l + s_r) / 2, dth = (s_r - s_l) / b, and the true wheels
//    turned (ds -+ dth b'/2) / r_l,r. Being linear, this holds for the
//    accumulated angles; slip the plant produces (ODE) stays in them.
// Exact for the kinematic plant and for rolling without slip; with slip,
// the slip is the wrapped plant's on the nominal contact geometry (the
// contact points 0.6 mm apart at a 0.4 % track error). Limits (wheel-speed
// clamp, servo acceleration) are the wrapped plant's, on its nominal
// wheels.
#pragma once

#include <memory>
#include <vector>

#include "formsim/physics/backend_decorator.h"

namespace formsim::physics {

/// A robot's true wheels, as relative errors on the nominal ones.
struct WheelErrors {
  double left_radius = 0.0;   ///< r_l = r (1 + left_radius)
  double right_radius = 0.0;  ///< r_r = r (1 + right_radius)
  double separation = 0.0;    ///< b' = b (1 + separation)
  bool any() const {
    return left_radius != 0.0 || right_radius != 0.0 || separation != 0.0;
  }
};

class TrueWheelsBackend final : public BackendDecorator {
 public:
  /// `errors[i]` are robot i's (one per robot already in `plant`);
  /// `separation_m` is the nominal track b (the nominal radius cancels out
  /// of both maps).
  TrueWheelsBackend(std::unique_ptr<Backend> plant,
                    std::vector<WheelErrors> errors, double separation_m);

  /// The twist the plant is asked for when robot i's drive gets u.
  Twist2 plantCommand(std::size_t i, const Twist2& u) const;
  const WheelErrors& errors(std::size_t i) const { return errors_[i]; }

  void setCommand(std::size_t i, const Twist2& u) override {
    plant().setCommand(i, plantCommand(i, u));
  }
  WheelAngles wheelAngles(std::size_t i) const override;

 private:
  std::vector<WheelErrors> errors_;
  double b_;
};

}  // namespace formsim::physics
