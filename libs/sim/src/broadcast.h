// formsim sim (internal): what each robot that others follow broadcasts.
#pragma once

#include <cstddef>
#include <vector>

#include "formsim/core/schedule.h"
#include "formsim/physics/backend.h"
#include "formsim/sensors/link.h"
#include "formsim/sensors/odometry.h"

namespace formsim::sim::detail {

/// The broadcast of every robot that others follow, at [link] rate_hz:
/// with state_source = estimate or odometry the robot's own pose (its
/// estimate or its raw odometry: the caller passes which) and its mean
/// wheel speeds since its previous broadcast (a robot publishing what it
/// knows), else its ground truth when it is sent. With a broadcast rate above
/// the control rate only the newest is kept, as a receiver polling its socket
/// would.
class Broadcasts {
 public:
  Broadcasts(std::size_t robots, double rate_hz, bool from_robot,
             double tolerance_s)
      : from_robot_(from_robot),
        broadcaster_(robots, 0),
        state_(robots),
        last_counts_(robots),
        due_(1.0 / rate_hz, tolerance_s) {}

  /// Robot r broadcasts (someone follows it).
  void add(std::size_t r) { broadcaster_[r] = 1; }
  /// Whether the robots send their own state (not ground truth).
  bool fromRobot() const { return from_robot_; }

  /// Whether a broadcast is due at t_s; if so, with fromRobot(), every
  /// broadcaster takes its state now: its pose from `own_poses`, its
  /// speeds from its odometry's wheels.
  bool tick(double t_s, const std::vector<sensors::WheelOdometry>& odometry,
            const std::vector<Pose2>& own_poses) {
    due_now_ = due_.due(t_s);
    if (!due_now_ || !from_robot_) return due_now_;
    for (std::size_t i = 0; i < broadcaster_.size(); ++i) {
      if (!broadcaster_[i]) continue;
      const sensors::WheelOdometry& od = odometry[i];
      state_[i].state.pose = own_poses[i];
      state_[i].state.twist = od.twistSince(last_counts_[i], t_s - last_t_);
      last_counts_[i] = od.counts();
    }
    last_t_ = t_s;
    return true;
  }
  bool due() const { return due_now_; }

  /// Robot r's message at t_s (call only when due()).
  sensors::LinkMessage message(std::size_t r, double t_s,
                               const physics::GroundTruth& truth) const {
    sensors::LinkMessage m;
    m.stamp_s = t_s;
    if (from_robot_) {
      m.state = state_[r].state;
    } else {
      m.state.pose = truth.pose[r];
      m.state.twist = truth.twist[r];
    }
    return m;
  }

 private:
  bool from_robot_;
  std::vector<char> broadcaster_;
  std::vector<sensors::LinkMessage> state_;
  std::vector<sensors::WheelOdometry::Counts> last_counts_;
  double last_t_ = 0.0;
  PeriodicSchedule due_;
  bool due_now_ = false;
};

}  // namespace formsim::sim::detail
