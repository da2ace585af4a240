// formsim physics: TurtleBot3 Burgers as ODE rigid bodies.
//
// Every Burger has a chassis body: a box of the Burger's footprint for
// contacts against walls and robots, its mass placed with the centre of mass
// low and behind the axle, as in the URDF. A frictionless caster point holds
// the back up. Two wheel models (BurgerParams::model):
//  - hinged: two wheel bodies on hinge joints, each driven by an ODE velocity
//    motor with a torque limit, touching the ground with Coulomb friction.
//    Stepped with ODE's exact (Dantzig LCP) stepper: QuickStep's iterative
//    solver lets this stiff chain (wheel 30 g vs chassis 1.7 kg) drift
//    unless given many iterations. The reference model; about 19 constraint
//    rows per robot.
//  - lean: no wheel bodies. Each wheel is a ground contact under the wheel
//    whose surface moves at the commanded wheel speed along the robot's
//    heading (ODE contact motion, the velocity servo), with its traction
//    capped by the motor torque over the wheel radius and its lateral grip
//    by wheel friction; 7 rows per robot, several times faster, same
//    closed-form behaviour (tests/test_physics.cpp checks both). Encoders
//    then read the servo's wheel speed, which spins on when the wheel slips.
// Gravity, friction and contact softness do the rest: wheels slip, robots
// push each other and stop at walls.
//
// Free rolling in closed form (OdeParams::free_rolling, lean model): a lean
// Burger with no wall or robot near and its wheels well within their grip
// rolls without slip, and ODE's step then reduces to the unicycle driven by
// the servo's wheel speeds (its centre of mass moved by its velocity, its
// heading by ODE's quaternion update). Such a robot is taken out of ODE (its
// body disabled) and moved by that closed form; it is handed back to ODE,
// pose and velocity set, as soon as a wall or robot comes within
// handover_margin_m of its circumscribed circle or its servo asks more than
// grip_use_max of a wheel's traction cap or lateral grip; it leaves ODE again
// once clear by twice the margin, rolling (no contact point slipping or
// bouncing by more than release_slip_mps) and within its grip. Over 100 s of
// wavy driving this agrees with ODE stepping every robot to 0.03 mm and
// 0.006 mrad at 2 ms (tests/test_physics.cpp); every contact, push and slip
// is ODE's. A free robot's body stays where it left ODE and is never
// collided. Ground contacts are computed in closed
// form (a sphere on the plane z = 0) rather than by ODE's collider; only
// chassis boxes go through ODE's broad phase, robots in one hash space, walls
// in another. ODE's headers stay in the .cpp (PIMPL).
#pragma once

#include <memory>
#include <string>

#include "formsim/core/params.h"
#include "formsim/physics/backend.h"
#include "formsim/physics/burger.h"

namespace formsim::physics {

struct OdeParams {
  /// Fixed physics step [s]; set by the caller (the scenario's
  /// physics_dt_s, whose default this is), not part of visit().
  double step_s = 0.002;
  std::string stepper = "exact";      ///< exact (dWorldStep) | quickstep
  std::int64_t iterations = 20;       ///< QuickStep solver iterations
  double erp = 0.2;                   ///< joint error reduction [-]
  double cfm = 1e-6;                  ///< joint constraint force mixing
  double contact_erp = 0.2;           ///< contact softness: error reduction
  double contact_cfm = 1e-5;          ///< contact softness: force mixing
  double collision_debounce_s = 0.2;  ///< a contact ends after this gap [s]
  /// The hinged model's largest step [s]: a longer step_s is split into
  /// equal sub-steps no longer than this (the convergence study: at 5 ms a
  /// hinged Burger no longer pushes a parked one as at 0.25 ms). 0: never.
  double hinged_max_step_s = 0.0025;
  /// Lean robots rolling freely: "closed_form" (out of ODE while nothing
  /// is near and the wheels grip, see above) or "ode" (ODE steps every
  /// robot at every step).
  std::string free_rolling = "closed_form";
  double handover_margin_m = 0.05;  ///< hand to ODE within this gap [m]
  double grip_use_max = 0.8;        ///< of a wheel's traction and grip [-]
  double release_slip_mps = 1e-3;   ///< leave ODE below this slip [m/s]
  void visit(params::Visitor& v);
};

class OdeBackend final : public Backend {
 public:
  OdeBackend(const BurgerParams& burger, const OdeParams& ode);
  ~OdeBackend() override;
  OdeBackend(const OdeBackend&) = delete;
  OdeBackend& operator=(const OdeBackend&) = delete;

  const char* name() const override { return "ode"; }
  std::size_t addRobot(const Pose2& X_W0) override;
  std::size_t robotCount() const override;
  void addStaticBox(double x_min_m, double y_min_m, double x_max_m,
                    double y_max_m, double height_m) override;
  void setCommand(std::size_t i, const Twist2& u) override;
  void advance(double dt_s) override;
  Pose2 pose(std::size_t i) const override;
  Twist2 twist(std::size_t i) const override;
  WheelAngles wheelAngles(std::size_t i) const override;
  /// Both models: the wheels' Coulomb mu (hinged) or the lateral grip and
  /// the friction part of the traction cap (lean) of robot i.
  bool setWheelFriction(std::size_t i, double mu) override;
  bool modelsContacts() const override { return true; }
  std::size_t collisions() const override;
  const std::vector<Collision>& collisionLog() const override;
  bool inContact(std::size_t i) const override;
  double maxPenetration() const override;

  /// Sim time integrated so far [s].
  double time() const;
  /// The step ODE is actually stepped at [s]: step_s, or for the hinged
  /// model step_s split by hinged_max_step_s.
  double physicsStep() const;
  /// Height of robot i's frame B above the ground [m] (for tests: ~0).
  double height(std::size_t i) const;
  /// Whether ODE stepped robot i in the last physics step (false: it
  /// rolled freely in closed form).
  bool steppedByOde(std::size_t i) const;
  /// Robot-steps ODE stepped, over all robot-steps so far [-] (1 with
  /// free_rolling = ode or the hinged model).
  double odeShare() const;
  double solverShare() const override { return odeShare(); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::physics
