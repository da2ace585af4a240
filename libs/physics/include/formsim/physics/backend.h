// formsim physics: the robot-dynamics backend interface.
//
// A backend owns the ground-truth state of every robot. The simulation sets
// each robot's twist command once per control tick and asks the backend to
// advance by the control period; the backend sub-steps at its own fixed
// physics step. Robots are addressed by the index addRobot() returned.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "formsim/core/pose.h"

namespace formsim::physics {

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const char* name() const = 0;

  /// Adds a robot at pose X_W0 (at rest); returns its index.
  virtual std::size_t addRobot(const Pose2& X_W0) = 0;
  virtual std::size_t robotCount() const = 0;

  /// Twist command of robot i, held until the next call.
  virtual void setCommand(std::size_t i, const Twist2& u) = 0;
  /// Advances every robot by dt_s [s] (> 0).
  virtual void advance(double dt_s) = 0;

  /// Ground-truth pose of robot i in W.
  virtual Pose2 pose(std::size_t i) const = 0;
  /// Ground-truth twist of robot i in its own frame.
  virtual Twist2 twist(std::size_t i) const = 0;
  /// Number of contact onsets so far (robot-robot and robot-wall).
  virtual std::size_t collisions() const { return 0; }
};

}  // namespace formsim::physics
