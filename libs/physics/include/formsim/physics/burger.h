// formsim physics: the TurtleBot3 Burger's geometry, mass and drive.
//
// Robot frame B: origin at the middle of the wheel axle on the ground, x
// forward, y to the left, z up. Both wheel hinges turn about +y of B, so a
// positive wheel speed drives the robot forward on either side. (The thesis,
// eqs. 1-11...1-15, mounts the right wheel with its axis pointing outward,
// hence its minus signs on the right wheel; the physics are the same.)
// Differential-drive kinematics, r wheel radius, b wheel separation:
//   w_left  = (v - w b / 2) / r,   w_right = (v + w b / 2) / r
//   v = r (w_right + w_left) / 2,  w = r (w_right - w_left) / b
#pragma once

#include <string>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"

namespace formsim::physics {

/// Burger model parameters; defaults from the TurtleBot3 Burger datasheet
/// and URDF (138 x 178 x 192 mm, 1.8 kg with SBC and battery).
struct BurgerParams {
  /// ODE model: "hinged" (chassis + two wheel bodies on hinge joints with
  /// velocity motors, as Gazebo's TurtleBot3) or "lean" (one body; each
  /// wheel is a ground contact whose surface moves at the wheel speed, its
  /// traction capped by the motor torque and by friction). See ode_backend.h.
  std::string model = "lean";
  double wheel_radius_m = 0.033;
  double wheel_separation_m = 0.160;
  double wheel_width_m = 0.018;
  double wheel_mass_kg = 0.03;
  double length_m = 0.138;  ///< footprint along x
  double width_m = 0.178;   ///< footprint along y, wheels included
  double height_m = 0.192;
  double mass_kg = 1.8;         ///< total, wheels included
  double chassis_x_m = -0.032;  ///< footprint centre behind the axle (URDF)
  double com_height_m = 0.06;   ///< centre of mass above ground (battery low)
  double caster_x_m = -0.081;   ///< caster ball position behind the axle
  double caster_radius_m = 0.005;
  double max_wheel_radps = 0.22 / 0.033;  ///< gives the 0.22 m/s top speed
  double max_wheel_torque_Nm = 1.0;       ///< motor torque limit
  /// Wheel-speed servo acceleration limit [rad/s^2] (a motor profile;
  /// 100 rad/s^2 = 3.3 m/s^2 at the rim, 0 to 0.22 m/s in 67 ms). Without
  /// one, a step in the command asks the servo for an unbounded
  /// acceleration and the wheels slip: encoder odometry then drifts by
  /// decimetres in saturated manoeuvres. 0: none.
  double max_wheel_accel_radps2 = 100.0;
  double wheel_friction = 1.0;          ///< wheel-ground Coulomb mu
  double caster_friction = 0.0;         ///< caster-ground mu (ideal ball)
  double body_friction = 0.3;           ///< chassis vs walls/robots mu
  double encoder_ticks_per_rev = 4096;  ///< Dynamixel XL430
  void visit(params::Visitor& v);
  /// The footprint's circumscribed radius (half its diagonal) [m]: the
  /// circle clearances, avoidance and the laser's masks use, centred
  /// chassis_x_m ahead of the axle.
  double footprintRadius() const;
};

struct WheelSpeeds {
  double left_radps = 0.0;
  double right_radps = 0.0;
};

/// Wheel speeds for twist u (inverse kinematics above).
WheelSpeeds twistToWheels(const Twist2& u, double wheel_radius_m,
                          double wheel_separation_m);
/// Twist for wheel speeds (forward kinematics above).
Twist2 wheelsToTwist(const WheelSpeeds& s, double wheel_radius_m,
                     double wheel_separation_m);
/// Scales both wheel speeds by one factor so that neither exceeds max; the
/// curvature of the commanded path is kept.
WheelSpeeds clampWheels(const WheelSpeeds& s, double max_radps);

}  // namespace formsim::physics
