#include "formsim/follower/follower_component.h"

#include <mrpt/kinematics/CVehicleVelCmd_DiffDriven.h>
#include <mrpt/math/TPose2D.h>
#include <mrpt/math/TTwist2D.h>
#include <mrpt/nav/reactive/CRobot2NavInterface.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace formsim::follower {

FollowerComponent::FollowerComponent(
    mrpt::nav::CRobot2NavInterface& robot, const FollowerConfig& config,
    std::unique_ptr<formation::LeaderEstimator> estimator,
    std::unique_ptr<formation::Controller> controller)
    : robot_(&robot),
      config_(config),
      p_L_(config.slot.p_L()),
      estimator_(std::move(estimator)),
      controller_(std::move(controller)),
      vel_cmd_(std::make_unique<mrpt::kinematics::CVehicleVelCmd_DiffDriven>()),
      hint_(dynamic_cast<const HeadingHint*>(&robot)) {
  if (!estimator_ || !controller_)
    throw std::invalid_argument(
        "FollowerComponent needs an estimator and a controller");
}

FollowerComponent::~FollowerComponent() = default;
FollowerComponent::FollowerComponent(FollowerComponent&&) noexcept = default;
FollowerComponent& FollowerComponent::operator=(FollowerComponent&&) noexcept =
    default;

FollowerStep FollowerComponent::step(double t_s,
                                     const formation::LeaderMeasurement* msgs,
                                     std::size_t count) {
  FollowerStep out;
  if (count == 0) estimator_->step(t_s, nullptr);
  for (std::size_t i = 0; i < count; ++i) estimator_->step(t_s, &msgs[i]);
  out.estimate_valid = estimator_->initialized();

  mrpt::math::TPose2D pose, odom;
  mrpt::math::TTwist2D vel;
  mrpt::system::TTimeStamp stamp;
  std::string frame_id;  // short: no allocation (SSO)
  if (!robot_->getCurrentPoseAndSpeeds(pose, vel, stamp, odom, frame_id)) {
    ++failures_;
    out.robot_ok = false;
    robot_->stop(/*isEmergencyStop=*/true);
    return out;
  }
  const mrpt::math::TPose2D& own =
      config_.pose_input == PoseInput::odometry ? odom : pose;
  out.pose = {own.x, own.y, own.phi};
  if (!out.estimate_valid) return out;  // nothing to follow yet

  const formation::LeaderState& est = estimator_->state();
  double cf, sf;
  if (config_.pose_input != PoseInput::localization || !hint_ ||
      !hint_->localizationHeadingCosSin(cf, sf)) {
    cf = std::cos(own.phi);
    sf = std::sin(own.phi);
  }
  out.error = formation::trackingError(
      est.pose, estimator_->cosHeading(), estimator_->sinHeading(), est.twist,
      out.pose, cf, sf, p_L_, config_.slot.offset_m);
  Twist2 cmd =
      formation::saturate(controller_->command(out.error), config_.saturation);
  if (!std::isfinite(cmd.v) || !std::isfinite(cmd.w)) cmd = {0.0, 0.0};

  vel_cmd_->lin_vel = cmd.v;
  vel_cmd_->ang_vel = cmd.w;
  out.command = cmd;
  out.command_sent = true;
  if (!robot_->changeSpeeds(*vel_cmd_)) {
    ++failures_;
    out.robot_ok = false;
  }
  return out;
}

void FollowerComponent::stop() {
  if (!robot_->stop(/*isEmergencyStop=*/false)) ++failures_;
}

}  // namespace formsim::follower
