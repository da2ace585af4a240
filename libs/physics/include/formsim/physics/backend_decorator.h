// formsim physics: a backend that wraps another and forwards every call to
// it; a wrapper (faults, true wheels) overrides only what it changes.
#pragma once

#include <memory>
#include <vector>

#include "formsim/physics/backend.h"

namespace formsim::physics {

class BackendDecorator : public Backend {
 public:
  explicit BackendDecorator(std::unique_ptr<Backend> plant)
      : plant_(std::move(plant)) {}

  const char* name() const override { return plant_->name(); }
  /// Robots are those already in the wrapped plant: a wrapper adds none.
  std::size_t addRobot(const Pose2& X_W0) override;
  std::size_t robotCount() const override { return plant_->robotCount(); }
  void addStaticBox(double x0, double y0, double x1, double y1,
                    double h) override {
    plant_->addStaticBox(x0, y0, x1, y1, h);
  }
  void setCommand(std::size_t i, const Twist2& u) override {
    plant_->setCommand(i, u);
  }
  void advance(double dt_s) override { plant_->advance(dt_s); }
  Pose2 pose(std::size_t i) const override { return plant_->pose(i); }
  Twist2 twist(std::size_t i) const override { return plant_->twist(i); }
  void headingCosSin(std::size_t i, double& c, double& s) const override {
    plant_->headingCosSin(i, c, s);
  }
  WheelAngles wheelAngles(std::size_t i) const override {
    return plant_->wheelAngles(i);
  }
  bool setWheelFriction(std::size_t i, double mu) override {
    return plant_->setWheelFriction(i, mu);
  }
  bool modelsContacts() const override { return plant_->modelsContacts(); }
  std::size_t collisions() const override { return plant_->collisions(); }
  const std::vector<Collision>& collisionLog() const override {
    return plant_->collisionLog();
  }
  bool inContact(std::size_t i) const override { return plant_->inContact(i); }
  double maxPenetration() const override { return plant_->maxPenetration(); }
  double solverShare() const override { return plant_->solverShare(); }

 protected:
  Backend& plant() { return *plant_; }
  const Backend& plant() const { return *plant_; }

 private:
  std::unique_ptr<Backend> plant_;
};

}  // namespace formsim::physics
