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
    std::unique_ptr<formation::Controller> controller, CommandFilters filters,
    std::unique_ptr<formation::LeaderEstimator> second)
    : robot_(&robot),
      config_(config),
      estimator_(std::move(estimator)),
      second_(std::move(second)),
      controller_(std::move(controller)),
      filters_(std::move(filters)),
      vel_cmd_(std::make_unique<mrpt::kinematics::CVehicleVelCmd_DiffDriven>()),
      hint_(dynamic_cast<const HeadingHint*>(&robot)) {
  if (!estimator_ || !controller_)
    throw std::invalid_argument(
        "FollowerComponent needs an estimator and a controller");
  for (const auto& f : filters_)
    if (!f) throw std::invalid_argument("FollowerComponent: a null filter");
  in_.slot = config.slot;
  in_.p_L = config.slot.p_L();
  in_.second_separation_m = config.second_separation_m;
}

FollowerComponent::~FollowerComponent() = default;
FollowerComponent::FollowerComponent(FollowerComponent&&) noexcept = default;
FollowerComponent& FollowerComponent::operator=(FollowerComponent&&) noexcept =
    default;

namespace {
void fuse(formation::LeaderEstimator& est, double t_s, const Inbox& box) {
  if (box.count == 0) est.step(t_s, nullptr);
  for (std::size_t i = 0; i < box.count; ++i) est.step(t_s, &box.msgs[i]);
}

void fill(formation::LeaderEstimate& out, const formation::LeaderEstimator& est,
          double t_s) {
  out.valid = est.initialized();
  if (!out.valid) return;
  out.age_s = t_s - est.lastStamp();
  out.pose = est.state().pose;
  out.twist = est.state().twist;
  out.cos_th = est.cosHeading();
  out.sin_th = est.sinHeading();
}
}  // namespace

FollowerStep FollowerComponent::step(double t_s, Inbox leader, Inbox second) {
  FollowerStep out;
  fuse(*estimator_, t_s, leader);
  if (second_) fuse(*second_, t_s, second);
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
  formation::ControlInput& in = in_;
  in.dt_s = first_step_ ? 0.0 : t_s - in.t_s;
  in.t_s = t_s;
  first_step_ = false;
  const mrpt::math::TPose2D& own =
      config_.pose_source == PoseSource::odometry ? odom : pose;
  in.pose = {own.x, own.y, own.phi};
  if (config_.pose_source == PoseSource::odometry || !hint_ ||
      !hint_->localizationHeadingCosSin(in.cos_th, in.sin_th)) {
    in.cos_th = std::cos(own.phi);
    in.sin_th = std::sin(own.phi);
  }
  // curVelGlobal is in W; the twist is (v along the heading, w).
  in.twist = {vel.vx * in.cos_th + vel.vy * in.sin_th, vel.omega};
  // (Pointers set here, not kept: the component may have moved.)
  in.perception.obstacles_B = has_scan_ ? &scan_B_ : nullptr;
  in.perception.neighbours = has_neighbours_ ? &neighbours_ : nullptr;
  if (has_scan_) {
    // The scan's points, fixed in the world, in the robot's current B.
    scan_B_.resize(scan_W_.size());
    const double c = in.cos_th, sn = in.sin_th;
    for (std::size_t i = 0; i < scan_W_.size(); ++i) {
      const double dx = scan_W_[i].x - in.pose.x, dy = scan_W_[i].y - in.pose.y;
      scan_B_[i] = {c * dx + sn * dy, -sn * dx + c * dy};
    }
  }
  fill(in.leader, *estimator_, t_s);
  if (second_) fill(in.second, *second_, t_s);
  if (!out.estimate_valid) return out;  // nothing to follow yet
  // The leader's path as estimated (if slots along it may come); a slot
  // along it takes its point from there, in the estimated leader frame.
  if (config_.record_path) {
    const Pose2& lp = in.leader.pose;
    trail_.add({lp.x, lp.y});
    if (in.slot.along_path) {
      Point2 behind;
      if (trail_.pointBehind({lp.x, lp.y}, in.slot.separation_m, behind)) {
        const double dx = behind.x - lp.x, dy = behind.y - lp.y;
        in.p_L = {in.leader.cos_th * dx + in.leader.sin_th * dy,
                  -in.leader.sin_th * dx + in.leader.cos_th * dy};
      } else {
        in.p_L = in.slot.p_L();
      }
    }
  }

  formation::updateTrackingError(in);
  Twist2 cmd = controller_->command(in);
  out.law_command = cmd;
  for (const auto& f : filters_) cmd = f->filter(in, cmd);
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

void FollowerComponent::setScan(const std::vector<Point2>& points_B,
                                const Pose2& pose_at_scan) {
  const double c = std::cos(pose_at_scan.theta),
               sn = std::sin(pose_at_scan.theta);
  scan_W_.resize(points_B.size());
  for (std::size_t i = 0; i < points_B.size(); ++i)
    scan_W_[i] = {pose_at_scan.x + c * points_B[i].x - sn * points_B[i].y,
                  pose_at_scan.y + sn * points_B[i].x + c * points_B[i].y};
  has_scan_ = true;
}

void FollowerComponent::setSlot(const formation::Slot& slot) {
  config_.slot = slot;
  in_.slot = slot;
  in_.p_L = slot.p_L();
}

void FollowerComponent::setNeighbours(
    const std::vector<formation::Neighbour>& neighbours) {
  neighbours_ = neighbours;
  has_neighbours_ = true;
}

void FollowerComponent::setFootprint(double radius_m, double centre_x_m) {
  in_.perception.own_radius_m = radius_m;
  in_.perception.centre_x_m = centre_x_m;
}

void FollowerComponent::stop() {
  if (!robot_->stop(/*isEmergencyStop=*/false)) ++failures_;
}

}  // namespace formsim::follower
