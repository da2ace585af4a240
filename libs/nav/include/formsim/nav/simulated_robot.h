// formsim nav: a simulated Burger behind MRPT's CRobot2NavInterface.
//
// The adapter between a robot of a physics::Backend and everything in MRPT
// that drives robots through CRobot2NavInterface (the reactive navigators)
// and formsim's own follower::FollowerComponent. What it reports:
//  - curPose: the robot's localisation, by its PoseSource: ground truth (a
//    perfect localiser), its estimate (setBelief(): what the robot's
//    localization, a particle filter on the map, makes of its pose) or its
//    wheel odometry (no localiser: the leader navigating on its noisy
//    odometry, as in the thesis);
//  - curOdometry: its wheel odometry (ground truth if none is kept);
//  - curVelGlobal: the speeds of the same source, in W;
//  - timestamps and getNavigationTime(): sim time (see sim_clock.h);
//  - senseObstacles(): the beams of its latest laser scan that hit
//    something, as points in the robot frame B (the sensor's mount pose
//    applied); false until it has a scan.
// changeSpeeds() takes CVehicleVelCmd_DiffDriven (or any two-component
// command, read as v [m/s], w [rad/s]) and sets the backend's command;
// stop() sets zero. Navigation events are recorded with their sim time.
#pragma once

#include <mrpt/nav/reactive/CRobot2NavInterface.h>

#include <cstddef>
#include <string>
#include <vector>

#include "formsim/core/pose.h"
#include "formsim/core/pose_source.h"
#include "formsim/follower/follower_component.h"

namespace formsim::physics {
class Backend;
struct GroundTruth;
}  // namespace formsim::physics
namespace formsim::sensors {
class WheelOdometry;
struct LaserScan;
struct LaserParams;
}  // namespace formsim::sensors

namespace formsim::nav {

/// One navigation event, as MRPT's navigator reported it.
struct NavEvent {
  enum class Type {
    navigation_start,
    navigation_end,
    new_waypoint_target,
    waypoint_reached,
    waypoint_skipped,
    way_seems_blocked,
    apparent_collision,
    cannot_get_closer_to_blocked_target,
    waypoint_timeout,  ///< formsim: not reached within its time limit
    navigation_error,
  };
  double t_s = 0.0;
  Type type = Type::navigation_start;
  int waypoint = -1;  ///< index, or -1 when not about a waypoint
};
/// snake_case name of an event type ("waypoint_reached", ...).
const char* toString(NavEvent::Type t);
/// Number of events of type `t` in `events`.
std::size_t countEvents(const std::vector<NavEvent>& events, NavEvent::Type t);

class SimulatedRobot final : public mrpt::nav::CRobot2NavInterface,
                             public follower::HeadingHint {
 public:
  /// `odometry` may be null (then ground truth stands in for it); `t_s`
  /// points at the simulation's clock. All must outlive the adapter.
  SimulatedRobot(physics::Backend& backend, std::size_t robot,
                 const sensors::WheelOdometry* odometry, PoseSource source,
                 const double* t_s);

  /// Ground truth is read from this snapshot (taken once per tick by the
  /// simulation) instead of the backend; null: from the backend.
  void setGroundTruth(const physics::GroundTruth* truth) { truth_ = truth; }
  /// With PoseSource::estimate, curPose is read here (the caller keeps it
  /// current); null: the odometry.
  void setBelief(const Pose2* belief) { belief_ = belief; }
  ~SimulatedRobot() override;

  /// The latest scan of this robot's laser (kept by pointer: the caller
  /// keeps it alive until the next call), and the laser's parameters.
  void setScan(const sensors::LaserScan* scan,
               const sensors::LaserParams* params);

  std::size_t robot() const { return robot_; }
  const Twist2& lastCommand() const { return command_; }
  const std::vector<NavEvent>& events() const { return events_; }
  /// Number of events of type `t` so far.
  std::size_t count(NavEvent::Type t) const;

  // --- mrpt::nav::CRobot2NavInterface ---
  bool getCurrentPoseAndSpeeds(mrpt::math::TPose2D& curPose,
                               mrpt::math::TTwist2D& curVelGlobal,
                               mrpt::system::TTimeStamp& timestamp,
                               mrpt::math::TPose2D& curOdometry,
                               std::string& frame_id) override;
  bool changeSpeeds(const mrpt::kinematics::CVehicleVelCmd& vel_cmd) override;
  bool stop(bool isEmergencyStop = true) override;
  mrpt::kinematics::CVehicleVelCmd::Ptr getEmergencyStopCmd() override;
  mrpt::kinematics::CVehicleVelCmd::Ptr getStopCmd() override;
  bool senseObstacles(mrpt::maps::CSimplePointsMap& obstacles,
                      mrpt::system::TTimeStamp& timestamp) override;
  void sendNavigationStartEvent() override;
  void sendNavigationEndEvent() override;
  void sendWaypointReachedEvent(int waypoint_index,
                                bool reached_nSkipped) override;
  void sendNewWaypointTargetEvent(int waypoint_index) override;
  void sendNavigationEndDueToErrorEvent() override;
  void sendWaySeemsBlockedEvent() override;
  void sendApparentCollisionEvent() override;
  void sendCannotGetCloserToBlockedTargetEvent() override;
  double getNavigationTime() override;
  void resetNavigationTimer() override;

  // --- follower::HeadingHint: cos/sin of the last reported curPose ---
  bool localizationHeadingCosSin(double& c, double& s) const override;

 private:
  void record(NavEvent::Type t, int waypoint = -1);

  physics::Backend* backend_;
  std::size_t robot_;
  const sensors::WheelOdometry* odometry_;
  PoseSource source_;
  const physics::GroundTruth* truth_ = nullptr;
  const Pose2* belief_ = nullptr;
  const double* t_s_;
  const sensors::LaserScan* scan_ = nullptr;
  const sensors::LaserParams* laser_ = nullptr;
  Twist2 command_{0.0, 0.0};
  double c_ = 1.0, s_ = 0.0;  ///< cos/sin of the last reported curPose
  double nav_timer_start_s_ = 0.0;
  std::vector<NavEvent> events_;
  std::vector<Point2> points_;  ///< scratch: the scan's hits in B
};

}  // namespace formsim::nav
