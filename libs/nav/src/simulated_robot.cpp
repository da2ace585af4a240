#include "formsim/nav/simulated_robot.h"

#include <mrpt/kinematics/CVehicleVelCmd_DiffDriven.h>
#include <mrpt/maps/CSimplePointsMap.h>

#include <algorithm>
#include <cmath>
#include <typeinfo>

#include "formsim/nav/sim_clock.h"
#include "formsim/physics/backend.h"
#include "formsim/sensors/laser.h"
#include "formsim/sensors/odometry.h"

namespace formsim::nav {

const char* toString(NavEvent::Type t) {
  switch (t) {
    case NavEvent::Type::navigation_start:
      return "navigation_start";
    case NavEvent::Type::navigation_end:
      return "navigation_end";
    case NavEvent::Type::new_waypoint_target:
      return "new_waypoint_target";
    case NavEvent::Type::waypoint_reached:
      return "waypoint_reached";
    case NavEvent::Type::waypoint_skipped:
      return "waypoint_skipped";
    case NavEvent::Type::way_seems_blocked:
      return "way_seems_blocked";
    case NavEvent::Type::apparent_collision:
      return "apparent_collision";
    case NavEvent::Type::cannot_get_closer_to_blocked_target:
      return "cannot_get_closer_to_blocked_target";
    case NavEvent::Type::waypoint_timeout:
      return "waypoint_timeout";
    case NavEvent::Type::navigation_error:
      return "navigation_error";
  }
  return "unknown";
}

SimulatedRobot::SimulatedRobot(physics::Backend& backend, std::size_t robot,
                               const sensors::WheelOdometry* odometry,
                               PoseSource source, const double* t_s)
    : backend_(&backend),
      robot_(robot),
      odometry_(odometry),
      source_(source),
      t_s_(t_s) {
  // MRPT's navigators log through this object; formsim reports events
  // itself, so only warnings and errors get through.
  setMinLoggingLevel(mrpt::system::LVL_WARN);
}

SimulatedRobot::~SimulatedRobot() = default;

void SimulatedRobot::setScan(const sensors::LaserScan* scan,
                             const sensors::LaserParams* params) {
  scan_ = scan;
  laser_ = params;
}

std::size_t countEvents(const std::vector<NavEvent>& events, NavEvent::Type t) {
  return static_cast<std::size_t>(
      std::count_if(events.begin(), events.end(),
                    [t](const NavEvent& e) { return e.type == t; }));
}

std::size_t SimulatedRobot::count(NavEvent::Type t) const {
  return countEvents(events_, t);
}

bool SimulatedRobot::getCurrentPoseAndSpeeds(
    mrpt::math::TPose2D& curPose, mrpt::math::TTwist2D& curVelGlobal,
    mrpt::system::TTimeStamp& timestamp, mrpt::math::TPose2D& curOdometry,
    std::string& frame_id) {
  (void)frame_id;  // "map", the caller's default
  Pose2 p;
  Twist2 u;
  if (source_ != PoseSource::ground_truth && odometry_) {
    p = source_ == PoseSource::estimate && belief_ ? *belief_
                                                   : odometry_->pose();
    u = odometry_->twist();
    c_ = std::cos(p.theta);
    s_ = std::sin(p.theta);
  } else if (truth_) {
    p = truth_->pose[robot_];
    u = truth_->twist[robot_];
    c_ = truth_->cos_th[robot_];
    s_ = truth_->sin_th[robot_];
  } else {
    p = backend_->pose(robot_);
    u = backend_->twist(robot_);
    backend_->headingCosSin(robot_, c_, s_);
  }
  const Pose2& odo = odometry_ ? odometry_->pose() : p;
  curPose = {p.x, p.y, p.theta};
  curOdometry = {odo.x, odo.y, odo.theta};
  curVelGlobal = {u.v * c_, u.v * s_, u.w};
  timestamp = simStamp(*t_s_);
  return true;
}

bool SimulatedRobot::changeSpeeds(
    const mrpt::kinematics::CVehicleVelCmd& vel_cmd) {
  using DiffDriven = mrpt::kinematics::CVehicleVelCmd_DiffDriven;
  Twist2 u;
  // The exact type first: a type_info compare, not a dynamic_cast walk
  // (this is on every follower's every tick).
  if (typeid(vel_cmd) == typeid(DiffDriven)) {
    const auto& dd = static_cast<const DiffDriven&>(vel_cmd);
    u = {dd.lin_vel, dd.ang_vel};
  } else if (const auto* dd = dynamic_cast<const DiffDriven*>(&vel_cmd)) {
    u = {dd->lin_vel, dd->ang_vel};
  } else if (vel_cmd.getVelCmdLength() == 2) {
    u = {vel_cmd.getVelCmdElement(0), vel_cmd.getVelCmdElement(1)};
  } else {
    return false;  // a holonomic or other command: not a Burger's
  }
  if (!std::isfinite(u.v) || !std::isfinite(u.w)) return false;
  command_ = u;
  backend_->setCommand(robot_, u);
  return true;
}

bool SimulatedRobot::stop(bool isEmergencyStop) {
  (void)isEmergencyStop;
  command_ = {0.0, 0.0};
  backend_->setCommand(robot_, command_);
  return true;
}

mrpt::kinematics::CVehicleVelCmd::Ptr SimulatedRobot::getEmergencyStopCmd() {
  return getStopCmd();
}

mrpt::kinematics::CVehicleVelCmd::Ptr SimulatedRobot::getStopCmd() {
  return std::make_shared<mrpt::kinematics::CVehicleVelCmd_DiffDriven>();
}

bool SimulatedRobot::senseObstacles(mrpt::maps::CSimplePointsMap& obstacles,
                                    mrpt::system::TTimeStamp& timestamp) {
  obstacles.clear();
  if (!scan_ || !laser_) return false;
  sensors::scanPointsB(*scan_, *laser_, points_);
  obstacles.reserve(points_.size());
  for (const Point2& q : points_)
    obstacles.insertPointFast(static_cast<float>(q.x), static_cast<float>(q.y),
                              0.0f);
  timestamp = simStamp(scan_->t_s);
  return true;
}

void SimulatedRobot::record(NavEvent::Type t, int waypoint) {
  events_.push_back({*t_s_, t, waypoint});
}

void SimulatedRobot::sendNavigationStartEvent() {
  record(NavEvent::Type::navigation_start);
}
void SimulatedRobot::sendNavigationEndEvent() {
  record(NavEvent::Type::navigation_end);
}
void SimulatedRobot::sendWaypointReachedEvent(int waypoint_index,
                                              bool reached_nSkipped) {
  record(reached_nSkipped ? NavEvent::Type::waypoint_reached
                          : NavEvent::Type::waypoint_skipped,
         waypoint_index);
}
void SimulatedRobot::sendNewWaypointTargetEvent(int waypoint_index) {
  record(NavEvent::Type::new_waypoint_target, waypoint_index);
}
void SimulatedRobot::sendNavigationEndDueToErrorEvent() {
  record(NavEvent::Type::navigation_error);
}
void SimulatedRobot::sendWaySeemsBlockedEvent() {
  record(NavEvent::Type::way_seems_blocked);
}
void SimulatedRobot::sendApparentCollisionEvent() {
  record(NavEvent::Type::apparent_collision);
}
void SimulatedRobot::sendCannotGetCloserToBlockedTargetEvent() {
  record(NavEvent::Type::cannot_get_closer_to_blocked_target);
}

bool SimulatedRobot::localizationHeadingCosSin(double& c, double& s) const {
  c = c_;  // of the pose the last getCurrentPoseAndSpeeds() reported
  s = s_;
  return true;
}

double SimulatedRobot::getNavigationTime() {
  return *t_s_ - nav_timer_start_s_;
}
void SimulatedRobot::resetNavigationTimer() { nav_timer_start_s_ = *t_s_; }

}  // namespace formsim::nav
