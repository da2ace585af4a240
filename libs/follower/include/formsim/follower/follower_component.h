// formsim follower: a formation follower as a component of an MRPT
// navigation stack.
//
// FollowerComponent runs one follower's leader-state estimator and
// formation controller on top of any robot MRPT can drive: it talks to its
// own robot only through mrpt::nav::CRobot2NavInterface (the interface
// MRPT's reactive navigators use), so the same object steers a simulated
// formsim Burger, MRPT's own CVehicleSimul_DiffDriven, or a real Burger
// whose driver implements that interface. The leader's state comes in as
// LeaderMeasurement messages (pose, twist, send stamp) from whatever link
// the application has.
//
// One call to step(t, msg) is one control period:
//  1. the estimator fuses `msg` if there is one (late messages are
//     extrapolated by their stamp) or predicts through the gap;
//  2. the robot is asked for its pose (getCurrentPoseAndSpeeds): the
//     localisation pose `curPose` or the raw odometry `curOdometry`, by
//     FollowerConfig::pose_input;
//  3. the tracking error of the slot is computed from the estimate and that
//     pose, the control law gives (v, w), it is saturated to the robot's
//     limits keeping its curvature, and sent with changeSpeeds() as a
//     CVehicleVelCmd_DiffDriven.
// Before the first leader message nothing is sent. If the robot cannot
// report its pose, the component sends an emergency stop() and counts the
// failure; a non-finite command is replaced by a stop.
#pragma once

#include <cstddef>
#include <memory>

#include "formsim/core/pose.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/slot.h"

namespace mrpt::nav {
class CRobot2NavInterface;
}
namespace mrpt::kinematics {
class CVehicleVelCmd_DiffDriven;
}

namespace formsim::follower {

/// Which pose of its robot a follower controls on.
enum class PoseInput {
  localization,  ///< curPose of getCurrentPoseAndSpeeds (map frame)
  odometry,      ///< curOdometry (drifts, locally smooth)
};

struct FollowerConfig {
  formation::Slot slot;
  formation::SaturationParams saturation;
  PoseInput pose_input = PoseInput::localization;
};

/// Optional, for robots that already know cos/sin of their heading (a
/// simulator keeping its rotation): a CRobot2NavInterface that also derives
/// from HeadingHint saves the component two trig calls per step. It must
/// describe the same pose getCurrentPoseAndSpeeds() reported as
/// curPose in that step.
class HeadingHint {
 public:
  virtual ~HeadingHint() = default;
  /// cos and sin of curPose.phi; false if not known (then computed).
  virtual bool localizationHeadingCosSin(double& c, double& s) const = 0;
};

/// What one step did.
struct FollowerStep {
  bool robot_ok = true;            ///< the robot answered every call
  bool estimate_valid = false;     ///< a leader message has been received
  bool command_sent = false;       ///< changeSpeeds() was called
  Twist2 command;                  ///< the saturated command (0 if none)
  Pose2 pose;                      ///< the robot pose it controlled on
  formation::TrackingError error;  ///< from the estimate (if valid)
};

class FollowerComponent {
 public:
  /// `robot` must outlive the component.
  FollowerComponent(mrpt::nav::CRobot2NavInterface& robot,
                    const FollowerConfig& config,
                    std::unique_ptr<formation::LeaderEstimator> estimator,
                    std::unique_ptr<formation::Controller> controller);
  ~FollowerComponent();
  FollowerComponent(FollowerComponent&&) noexcept;
  FollowerComponent& operator=(FollowerComponent&&) noexcept;

  /// One control period at time t_s [s] (monotonic; the same clock as the
  /// messages' stamps). `msg` is the newest leader message received since
  /// the last step, or null.
  FollowerStep step(double t_s, const formation::LeaderMeasurement* msg) {
    return step(t_s, msg, msg ? 1 : 0);
  }
  /// The same with every message received since the last step (`count` of
  /// them at `msgs`, oldest stamp first: a lossy, late link can deliver
  /// several at once); each is fused in turn.
  FollowerStep step(double t_s, const formation::LeaderMeasurement* msgs,
                    std::size_t count);

  /// Stops the robot (normal stop, e.g. at the end of a mission).
  void stop();

  const formation::LeaderEstimator& estimator() const { return *estimator_; }
  const FollowerConfig& config() const { return config_; }
  /// Calls to the robot that failed so far.
  std::size_t robotFailures() const { return failures_; }

 private:
  mrpt::nav::CRobot2NavInterface* robot_;
  FollowerConfig config_;
  Point2 p_L_;  ///< the slot's desired point in the leader frame
  std::unique_ptr<formation::LeaderEstimator> estimator_;
  std::unique_ptr<formation::Controller> controller_;
  /// The command object sent each step (reused: MRPT's allocates).
  std::unique_ptr<mrpt::kinematics::CVehicleVelCmd_DiffDriven> vel_cmd_;
  const HeadingHint* hint_ = nullptr;  ///< the robot's, if it offers one
  std::size_t failures_ = 0;
};

}  // namespace formsim::follower
