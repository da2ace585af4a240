// formsim physics: the kinematic backend.
//
// Ideal unicycles (thesis eq. 1-9): each robot's twist command is applied
// instantly and integrated exactly along its arc, so the result does not
// depend on a step size. This reproduces the thesis's MATLAB results and
// scales to very large swarms: state is kept as structure-of-arrays so that
// advance() is one tight loop over contiguous doubles.
#pragma once

#include <vector>

#include "formsim/physics/backend.h"

namespace formsim::physics {

class KinematicBackend final : public Backend {
 public:
  const char* name() const override { return "kinematic"; }
  std::size_t addRobot(const Pose2& X_W0) override;
  std::size_t robotCount() const override { return x_.size(); }
  void setCommand(std::size_t i, const Twist2& u) override;
  void advance(double dt_s) override;
  Pose2 pose(std::size_t i) const override;
  Twist2 twist(std::size_t i) const override;

 private:
  std::vector<double> x_, y_, th_, v_, w_;
};

}  // namespace formsim::physics
