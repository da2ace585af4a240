// formsim physics: the kinematic backend.
//
// Ideal unicycles (thesis eq. 1-9): each robot's twist command is applied
// instantly and integrated exactly along its arc, so the result does not
// depend on a step size. This reproduces the thesis's MATLAB results and
// scales to very large swarms: state is kept as structure-of-arrays so that
// advance() is one tight loop over contiguous doubles. There are no
// contacts: robots pass through walls and each other.
#pragma once

#include <vector>

#include "formsim/physics/backend.h"
#include "formsim/physics/burger.h"

namespace formsim::physics {

class KinematicBackend final : public Backend {
 public:
  /// `burger` gives the wheel geometry for the simulated encoders.
  explicit KinematicBackend(const BurgerParams& burger = {});
  const char* name() const override { return "kinematic"; }
  std::size_t addRobot(const Pose2& X_W0) override;
  std::size_t robotCount() const override { return x_.size(); }
  void addStaticBox(double, double, double, double, double) override {}
  void setCommand(std::size_t i, const Twist2& u) override;
  void advance(double dt_s) override;
  Pose2 pose(std::size_t i) const override;
  Twist2 twist(std::size_t i) const override;
  WheelAngles wheelAngles(std::size_t i) const override;
  void headingCosSin(std::size_t i, double& c, double& s) const override {
    c = c_[i];
    s = s_[i];
  }
  bool modelsContacts() const override { return false; }
  std::size_t collisions() const override { return 0; }
  bool inContact(std::size_t) const override { return false; }

 private:
  double r_, b_;
  std::vector<double> x_, y_, th_, v_, w_, wl_, wr_;
  std::vector<double> c_, s_;  // cos/sin of th_, kept with it
};

}  // namespace formsim::physics
