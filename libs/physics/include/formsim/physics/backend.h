// formsim physics: the robot-dynamics backend interface.
//
// A backend owns the ground-truth state of every robot. The simulation sets
// each robot's twist command once per control tick and asks the backend to
// advance by the control period; the backend sub-steps at its own fixed
// physics step. Robots are addressed by the index addRobot() returned.
#pragma once

#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "formsim/core/pose.h"

namespace formsim::physics {

/// Accumulated (unwrapped) wheel rotation since the robot was added [rad].
struct WheelAngles {
  double left_rad = 0.0;
  double right_rad = 0.0;
};

/// One collision: a contact onset (robot-robot or robot-wall) and how long
/// the contact lasted (contact again within the debounce gap continues it).
struct Collision {
  double t_s = 0.0;         ///< onset [s]
  std::size_t robot = 0;    ///< the robot (for a pair: the higher index)
  long other = -1;          ///< the other robot's index, or -1: a wall
  double duration_s = 0.0;  ///< last touch - onset [s]
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const char* name() const = 0;

  /// Adds a robot at pose X_W0 (at rest); returns its index.
  virtual std::size_t addRobot(const Pose2& X_W0) = 0;
  virtual std::size_t robotCount() const = 0;
  /// Adds static wall geometry: an axis-aligned box standing on the ground.
  /// Backends without contacts ignore it.
  virtual void addStaticBox(double x_min_m, double y_min_m, double x_max_m,
                            double y_max_m, double height_m) = 0;

  /// Twist command of robot i, held until the next call.
  virtual void setCommand(std::size_t i, const Twist2& u) = 0;
  /// Advances every robot by dt_s [s] (> 0).
  virtual void advance(double dt_s) = 0;

  /// Ground-truth pose of robot i's frame B in W.
  virtual Pose2 pose(std::size_t i) const = 0;
  /// Ground-truth twist of robot i in its own frame.
  virtual Twist2 twist(std::size_t i) const = 0;
  /// cos and sin of robot i's heading (backends that keep them return them
  /// without recomputing).
  virtual void headingCosSin(std::size_t i, double& c, double& s) const {
    const double th = pose(i).theta;
    c = std::cos(th);
    s = std::sin(th);
  }
  /// Wheel rotation of robot i, what its encoders measure.
  virtual WheelAngles wheelAngles(std::size_t i) const = 0;

  /// Sets robot i's wheel-ground friction coefficient mu from now on (a
  /// wet or slippery patch: wheel slip). Returns false, changing nothing,
  /// on a backend without friction (the kinematic one).
  virtual bool setWheelFriction(std::size_t i, double mu) {
    (void)i;
    (void)mu;
    return false;
  }

  /// Whether contacts are simulated at all (false: collisions() is 0).
  virtual bool modelsContacts() const = 0;
  /// Number of contact onsets so far (robot-robot and robot-wall).
  virtual std::size_t collisions() const = 0;
  /// Every collision so far, in onset order (empty without contacts).
  virtual const std::vector<Collision>& collisionLog() const {
    static const std::vector<Collision> none;
    return none;
  }
  /// Whether robot i touched a wall or a robot during the last advance().
  virtual bool inContact(std::size_t i) const = 0;
  /// Deepest chassis contact so far (robot-robot or robot-wall; the
  /// collider's penetration depth) [m]; 0 without contacts.
  virtual double maxPenetration() const { return 0.0; }
  /// Robot-steps the rigid-body solver stepped, over all robot-steps so
  /// far [-]: 0 for a backend without one (kinematic); the ODE backend's
  /// closed-form free rolling lowers it.
  virtual double solverShare() const { return 0.0; }
};

/// Every robot's ground truth at one instant, read from the backend once
/// per control tick and shared by everything that needs it that tick (the
/// robot adapters of ground-truth-localised robots, the metrics, the
/// lasers, the observers).
struct GroundTruth {
  std::vector<Pose2> pose;
  std::vector<Twist2> twist;
  std::vector<double> cos_th, sin_th;  ///< of pose[i].theta

  void capture(const Backend& b) {
    const std::size_t n = b.robotCount();
    pose.resize(n);
    twist.resize(n);
    cos_th.resize(n);
    sin_th.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      pose[i] = b.pose(i);
      twist[i] = b.twist(i);
      b.headingCosSin(i, cos_th[i], sin_th[i]);
    }
  }
};

}  // namespace formsim::physics
